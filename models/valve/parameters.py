"""The parameters of a servovalve (:mod:`models.valve.servovalve`): its flow gain, spool, laps, leakage, port
volumes and oil, with the flow coefficients and metering edges derived from them and the rules
they must meet together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import constants as k
from ..cavitation import atmospheric_pressure_param, below_vapour, cavitation_param, vapour_pressure_param
from .edges import Edges
from ..numerics import orifice_flow
from ..oil import air_fraction_param, polytropic_exponent_param
from ..parameters import FINITE, GAUGE_PRESSURE, NONNEGATIVE, POSITIVE, Parameters, Problem, one_of, param
from .spool import SPOOL_DYNAMICS

@dataclass(frozen=True)
class ServovalveParameters(Parameters):
    """Parameters of the servovalve (defaults: the thesis's Table II and Appendix E)."""

    component = "Servovalve"

    supply_pressure: float = param(k.SUPPLY_PRESSURE, "Pa", "supply pressure Ps at port P (with a line connected "
                                   "there: its pressure at the start)", GAUGE_PRESSURE)
    tank_pressure: float = param(0.0, "Pa", "tank (return) pressure Pt at port T (with a line connected there: "
                                 "its pressure at the start)", GAUGE_PRESSURE)
    spool_gain: float = param(k.SPOOL_GAIN, "m/A", "spool displacement per unit current, Ki", POSITIVE)
    rated_current: float = param(20 * k.MILLIAMPERE, "A", "current at which the spool stops (saturates)", POSITIVE)
    spool_dynamics: str = param("static", "", "current to spool position: 'static' (at once, the thesis), "
                                "'first_order' (spool_time_constant) or 'second_order' (spool_natural_frequency, "
                                "spool_damping)", one_of(*SPOOL_DYNAMICS))
    spool_time_constant: float = param(1.6e-3, "s", "time constant tau of a first-order spool", POSITIVE)
    spool_natural_frequency: float = param(100.0, "Hz", "natural frequency of a second-order spool", POSITIVE)
    spool_damping: float = param(0.7, "1", "damping ratio zeta of a second-order spool", POSITIVE)
    spool_stroke: float = param(0.0, "m", "hard stop of the spool, |x_v| <= spool_stroke (0: spool_gain * "
                                "rated_current, where the rated current puts it)", NONNEGATIVE)
    null_bias: float = param(0.0, "A", "null bias: the current at which the spool is centred", FINITE)
    hysteresis: float = param(0.0, "A", "full width in current of the spool's hysteresis loop, a play "
                              "operator (0: none)", NONNEGATIVE)
    orifice_width: float = param(k.ORIFICE_WIDTH, "m", "width w of each metering orifice", POSITIVE)
    discharge_coefficient: float = param(k.DISCHARGE_COEFFICIENT, "1", "orifice discharge coefficient Cd", POSITIVE)
    density: float = param(k.DENSITY, "kg/m3", "oil density rho", POSITIVE)
    bulk_modulus: float = param(k.BULK_MODULUS, "Pa", "bulk modulus beta of the oil (of the liquid, with air)",
                                POSITIVE)
    air_fraction: float = air_fraction_param()
    polytropic_exponent: float = polytropic_exponent_param()
    atmospheric_pressure: float = atmospheric_pressure_param()
    cavitation: str = cavitation_param("in each port volume")
    vapour_pressure: float = vapour_pressure_param()
    port_volume_A: float = param(k.PORT_VOLUME, "m3", "oil volume at port A (0: none, the pressure is algebraic)",
                                 NONNEGATIVE)
    port_volume_B: float = param(k.PORT_VOLUME, "m3", "oil volume at port B (0: none, the pressure is algebraic)",
                                 NONNEGATIVE)
    transition_pressure: float = param(1e4, "Pa", "pressure drop below which orifice flow turns linear "
                                       "(regularisation of sqrt(dp))", POSITIVE)
    initial_pressure_A: float = param(0.0, "Pa", "pressure at port A at the start", GAUGE_PRESSURE)
    initial_pressure_B: float = param(0.0, "Pa", "pressure at port B at the start", GAUGE_PRESSURE)
    underlap: float = param(0.0, "m", "signed lap u of the four metering edges: > 0 underlapped (each edge open by "
                            "u at null), < 0 overlapped (no flow while |x_v| < -u), 0 critical centre", FINITE)
    null_leakage: float = param(0.0, "m3/s", "leakage from P to T at null with A and B blocked, at supply_pressure "
                                "and tank_pressure (a turbulent leakage opening at every edge; an underlap's own "
                                "null flow adds to it)", NONNEGATIVE)
    port_volume_P: float = param(k.PORT_VOLUME, "m3", "oil volume at port P, whose pressure is a state when a line "
                                 "is connected there (unconnected: the ideal supply_pressure)", POSITIVE)
    port_volume_T: float = param(k.PORT_VOLUME, "m3", "oil volume at port T, whose pressure is a state when a line "
                                 "is connected there (unconnected: the ideal tank_pressure)", POSITIVE)

    def flow_coefficient(self, x_v: float) -> float:
        """The orifices' flow coefficient at a spool position (thesis eq 51-52).

        Parameters
        ----------
        x_v : float
            [m] the spool position.

        Returns
        -------
        float
            [m^3/(s*Pa^0.5)] ``K = Cd w |x_v| sqrt(2/rho)``.
        """
        return self.discharge_coefficient * self.orifice_width * abs(x_v) * math.sqrt(2 / self.density)

    def thesis_flow_coefficient(self, current: float) -> float:
        """:meth:`flow_coefficient` of the thesis's spool, ``x_v = Ki clip(i)``, multiplied in the
        original order (``Cd w Ki |i|``; ``Cd w (Ki i)`` differs in the last bit), so that the
        default valve gives today's results bit for bit.

        Parameters
        ----------
        current : float
            [A] the valve current; its magnitude is clipped at ``rated_current``.

        Returns
        -------
        float
            [m^3/(s*Pa^0.5)] ``K = Cd w Ki |i| sqrt(2/rho)``.
        """
        i = min(abs(current), self.rated_current)
        return self.discharge_coefficient * self.orifice_width * self.spool_gain * i * math.sqrt(2 / self.density)

    def edges(self) -> Edges:
        """The four metering edges of the full metering (:mod:`models.valve.edges`).

        Returns
        -------
        Edges
            ``Cd w sqrt(2/rho)`` per metre of opening, the ``underlap``, and the leakage opening
            ``x_l`` [m] that passes ``null_leakage`` at null with A and B blocked at
            ``supply_pressure`` and ``tank_pressure``: ``Q_n = 2 Cd w x_l sqrt((Ps - Pt)/rho)``,
            solved with the regularised orifice law (linear in the opening), so exactly.
        """
        k = self.discharge_coefficient * self.orifice_width * math.sqrt(2 / self.density)
        half = (self.supply_pressure - self.tank_pressure) / 2
        x_l = self.null_leakage / (2 * orifice_flow(k, half, self.transition_pressure)) if self.null_leakage else 0.0
        return Edges(k, self.underlap, x_l, self.transition_pressure)

    def _cross_checks(self) -> list[Problem]:
        found, full = [], self.spool_gain * self.rated_current
        if self.supply_pressure <= self.tank_pressure:
            found.append(Problem("supply_pressure", self.supply_pressure, "Pa",
                                 f"must exceed tank_pressure = {self.tank_pressure:g} Pa"))
        if 0 < self.spool_stroke < full:
            found.append(Problem("spool_stroke", self.spool_stroke, "m", f"must be at least spool_gain * rated_current "
                                 f"= {full:g} m, where the rated current puts the spool (0: exactly that); a shorter "
                                 f"stroke would cut the flow below the rated current (lower rated_current instead)"))
        if not abs(self.null_bias) < self.rated_current:
            found.append(Problem("null_bias", self.null_bias, "A",
                                 f"must lie within +-rated_current = +-{self.rated_current:g} A"))
        if self.hysteresis > self.rated_current:
            found.append(Problem("hysteresis", self.hysteresis, "A", f"must not exceed rated_current = "
                                 f"{self.rated_current:g} A (a servovalve's is a few per cent of it)"))
        if -self.underlap >= full:
            found.append(Problem("underlap", self.underlap, "m", f"an overlap of {-self.underlap:g} m is at least the "
                                 f"spool's stroke spool_gain * rated_current = {full:g} m, so the valve never opens; "
                                 f"must be > {-full:g} m"))
        if self.cavitation != "none":  # below_vapour is empty without cavitation
            found += [Problem(name, 0.0, "m3", "must be > 0 with cavitation on: a cavity needs the port's volume")
                      for name in ("port_volume_A", "port_volume_B") if getattr(self, name) == 0.0]
        for name in ("initial_pressure_A", "initial_pressure_B", "tank_pressure"):
            found += below_vapour(self, name, getattr(self, name))
        return found
