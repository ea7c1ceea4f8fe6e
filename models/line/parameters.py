"""The parameters of a line (:mod:`models.line.moc`): the pipe, the oil, the MOC grid and the options,
with the quantities derived from them and the rules they must meet together, those of the chosen
friction law (:mod:`models.line.friction`, :mod:`models.line.unsteady`) and of vapour cavities
(:mod:`models.line.cavitation`) among them: the strategies are made from checked parameters and
know nothing of these rules.

Where the thesis is wrong (its wave speed from the grid, ``thesis_grid_step``): see
:mod:`models.line.moc`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import constants as k
from ..cavitation import atmospheric_pressure_param, below_vapour, cavitation_param, vapour_pressure_param
from ..parameters import GAUGE_PRESSURE, NONNEGATIVE, POSITIVE, Parameters, Problem, between, one_of, param
from .weighting import WEIGHTINGS

MAX_WAVE_SPEED_DEVIATION = 0.5
"""Largest |c/c0 - 1| a ``time_step`` may impose before the line refuses it."""
MAX_SECTIONS = 10_000
"""The most sections a line takes: its state is ``2 N`` numbers (``N (terms + 3)`` with unsteady
friction) and its step a few microseconds per thousand sections; the thesis uses 2 to 32."""

FRICTION_MODELS = ("steady", "none", "unsteady")
"""The values of ``friction``, the first the default: each a strategy of
:data:`models.line.unsteady.LINE_FRICTIONS` (:mod:`models.line.friction`)."""
DVCM_FRICTIONS = ("steady", "none")
"""The values of ``friction`` that ``cavitation: dvcm`` works with: each a strategy of
:data:`models.line.cavitation.LINE_CAVITIES`."""


@dataclass(frozen=True)
class LineParameters(Parameters):
    """Parameters of a hydraulic line (defaults: the thesis's Table II, 10-inch line)."""

    component = "Line"

    length: float = param(k.LINE_LENGTH, "m", "length L of the line", POSITIVE)
    diameter: float = param(k.LINE_DIAMETER, "m", "inner diameter D of the tube", POSITIVE)
    sections: int = param(k.SECTIONS, "", "number N of MOC sections (the step is L/(N*c0))",
                          between(1, MAX_SECTIONS))
    bulk_modulus: float = param(k.BULK_MODULUS, "Pa", "effective bulk modulus beta of the oil", POSITIVE)
    density: float = param(k.DENSITY, "kg/m3", "oil density rho", POSITIVE)
    viscosity: float = param(k.VISCOSITY, "Pa.s", "absolute viscosity mu of the oil", NONNEGATIVE)
    friction: str = param("steady", "", "wall friction: 'steady' (laminar, R = 128*mu/(pi*D^4)), 'unsteady' "
                          "(steady plus Zielke's frequency-dependent part) or 'none'", one_of(*FRICTION_MODELS))
    weighting: str = param("zielke", "", "weighting function of unsteady friction: 'zielke' (exact series, terms "
                           "from the step) or 'trikha' (Trikha 1975, three terms)", one_of(*WEIGHTINGS))
    time_step: float = param(0.0, "s", "communication step h; 0 takes the natural step L/(N*c0)", NONNEGATIVE)
    thesis_grid_step: float = param(0.0, "s", "for comparison with the thesis only: > 0 takes the wave speed from "
                                    "the grid as the thesis's programs do (one section per step of this size, "
                                    "impedance rho*(2*dx/step)/A); 0 takes it from the oil", NONNEGATIVE)
    initial_pressure: float = param(0.0, "Pa", "pressure in the whole line at the start (at end a, with an "
                                    "initial_flow)", GAUGE_PRESSURE)
    cavitation: str = cavitation_param("at every interior MOC node (the end nodes' cavities are the connected "
                                       "Q-type components')")
    vapour_pressure: float = vapour_pressure_param()
    atmospheric_pressure: float = atmospheric_pressure_param()
    initial_flow: float = param(0.0, "m3/s", "steady flow towards end b at the start, the pressure falling from "
                                "initial_pressure at end a by the steady friction R*x*initial_flow")

    @property
    def area(self) -> float:
        """[m^2] flow area ``pi D^2 / 4``."""
        return math.pi * self.diameter**2 / 4

    @property
    def wave_speed(self) -> float:
        """[m/s] speed of sound in the oil, ``c0 = sqrt(beta/rho)``."""
        return math.sqrt(self.bulk_modulus / self.density)

    @property
    def wave_travel_time(self) -> float:
        """[s] time a wave takes from one end to the other, ``L/c0`` (``N h`` on the thesis's grid)."""
        if self.thesis_grid_step > 0:
            return self.sections * self.thesis_grid_step
        return self.length / self.wave_speed

    @property
    def natural_step(self) -> float:
        """[s] the Courant step ``L/(N c0)`` (the thesis's grid step when that is on)."""
        return self.wave_travel_time / self.sections

    def sections_for(self, step: float) -> int:
        """The sections that make the line's step ``step`` [s] nearest its Courant step: ``N =
        max(1, round(wave_travel_time / step))``, so that ``|c/c0 - 1| <= 1/(2 N)`` for a step of at
        most the wave travel time."""
        return max(1, round(self.wave_travel_time / step))

    @property
    def communication_step(self) -> float:
        """[s] the step the line runs at: ``time_step`` if set, else the natural step."""
        return self.time_step if self.time_step > 0 else self.natural_step

    @property
    def effective_wave_speed(self) -> float:
        """[m/s] ``L/(N h)``: the wave speed the line has at its communication step."""
        return self.length / (self.sections * self.communication_step)

    @property
    def wave_speed_deviation(self) -> float:
        """[-] ``c/c0 - 1`` caused by running at a step other than the natural one."""
        return self.effective_wave_speed / self.wave_speed - 1.0

    @property
    def impedance(self) -> float:
        """[Pa*s/m^3] characteristic impedance ``beta/(A c)``, which keeps ``A L/beta`` exact (on the
        thesis's grid its ``Co*L = rho Co/A`` with ``Co = 2 dx/h``, module docstring)."""
        if self.thesis_grid_step > 0:
            return self.density * 2 * (self.length / self.sections) / self.thesis_grid_step / self.area
        return self.bulk_modulus / (self.area * self.effective_wave_speed)

    @property
    def resistance(self) -> float:
        """[Pa*s/m^4] friction resistance per unit length (0 with ``friction = 'none'``)."""
        if self.friction == "none":
            return 0.0
        return 128.0 * self.viscosity / (math.pi * self.diameter**4)

    @property
    def half_friction(self) -> float:
        """[Pa*s/m^3] the steady friction of half a section, ``R dx/2 = R L/(2 N)``, which every
        friction law has along its characteristics (0 with ``friction = 'none'``)."""
        return self.resistance * self.length / self.sections / 2

    @property
    def dimensionless_step(self) -> float:
        """[-] the step in Zielke's time ``tau = nu t / r^2`` (``nu = mu/rho``, ``r = D/2``)."""
        return self.viscosity / self.density * self.communication_step / (self.diameter / 2) ** 2

    @property
    def volume(self) -> float:
        """[m^3] oil volume ``A L``."""
        return self.area * self.length

    def initial_node_pressures(self) -> np.ndarray:
        """[Pa] nodes ``0..N`` at the start: ``initial_pressure`` less ``R x initial_flow``."""
        p0, q0, n = float(self.initial_pressure), float(self.initial_flow), self.sections
        if q0 == 0.0:
            return np.full(n + 1, p0)
        return p0 - self.resistance * q0 * self.length * (np.arange(n + 1) / n)

    def _cross_checks(self) -> list[Problem]:
        found = []
        if self.thesis_grid_step > 0:
            # The deviation from c0 is the artifact itself; the step must be the grid's.
            if self.time_step > 0 and abs(self.time_step / self.thesis_grid_step - 1) > 1e-9:
                found.append(Problem("time_step", self.time_step, "s",
                                     f"on the thesis's grid the line runs at its thesis_grid_step "
                                     f"{self.thesis_grid_step:.6g} s; use step: auto or that step"))
            dev = 0.0
        else:
            dev = self.wave_speed_deviation
        if abs(dev) > MAX_WAVE_SPEED_DEVIATION:
            best = self.sections_for(self.time_step)
            remedy = (f"use sections = {best} for this step" if best <= MAX_SECTIONS else
                      f"this step would need {best:.3g} sections (at most {MAX_SECTIONS}): use a longer step")
            found.append(Problem("time_step", self.time_step, "s",
                                 f"with {self.sections} sections this makes the wave speed "
                                 f"{100 * dev:+.0f}{'' if abs(dev) < 1e4 else f' (= {100 * dev:+.3g})'} % off "
                                 f"c0 = {self.wave_speed:.6g} m/s; {remedy}"))
        if math.isfinite(self.resistance * self.length * self.initial_flow + self.impedance * self.initial_flow):
            found.extend(self._cavitation_problems())
        else:
            found.append(Problem("initial_flow", self.initial_flow, "m3/s", "overflows the line's pressures "
                                 "(R*L*initial_flow, Zc*initial_flow): far outside any physical flow"))
        if self.friction == "unsteady":  # a friction with requirements of its own: those first
            found.extend(self._unsteady_problems())
            if found:
                return found
        half_friction = self.half_friction
        if half_friction >= self.impedance:
            need = self.resistance * self.length / (2 * self.impedance) + 1
            remedy = (f"use at least {math.ceil(need)} sections" if need <= MAX_SECTIONS else
                      f"no count up to {MAX_SECTIONS} sections is enough: the tube is far too narrow or long for "
                      f"its oil's viscosity")
            found.append(Problem("sections", self.sections, "",
                                 f"one section's friction R*dx/2 = {half_friction:.4g} Pa.s/m3 exceeds the "
                                 f"impedance Zc = {self.impedance:.4g} Pa.s/m3; {remedy}"))
        return found

    def _unsteady_problems(self) -> list[Problem]:
        """What unsteady friction needs: at least 2 sections and a viscosity > 0."""
        found = []
        if self.sections < 2:
            found.append(Problem("sections", self.sections, "", "unsteady friction needs at least 2 sections"))
        if self.viscosity <= 0:
            found.append(Problem("viscosity", self.viscosity, "Pa.s", "unsteady friction needs a viscosity > 0 "
                                                                     "(or friction: none)"))
        return found

    def _cavitation_problems(self) -> list[Problem]:
        """What ``cavitation: dvcm`` needs: a friction with cavities, a start above the vapour pressure."""
        if self.cavitation == "none":
            return []
        found = []
        if self.friction not in DVCM_FRICTIONS:
            found.append(Problem("cavitation", self.cavitation, "", f"the discrete vapour cavity model works with "
                                                                   f"friction 'steady' or 'none', not "
                                                                   f"{self.friction!r} (its weighting states "
                                                                   f"would need a cavity's two flows)"))
        found.extend(below_vapour(self, "initial_pressure", float(self.initial_node_pressures().min())))
        return found
