"""The parameters of the double-rod cylinder (:mod:`models.cylinder.model`) and its load: the
piston, the chambers, the friction law's coefficients (:mod:`models.cylinder.friction`), the
oil, the start, and the rules they must meet together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import constants as k
from ..cavitation import atmospheric_pressure_param, below_vapour, cavitation_param, vapour_pressure_param
from ..oil import air_fraction_param, polytropic_exponent_param
from ..parameters import FINITE, GAUGE_PRESSURE, NONNEGATIVE, POSITIVE, Parameters, Problem, at_least, between, param


@dataclass(frozen=True)
class CylinderParameters(Parameters):
    """Parameters of the double-rod cylinder and its load (defaults: the thesis's Table II)."""

    component = "Cylinder"

    bore: float = param(k.BORE, "m", "cylinder inner diameter", POSITIVE)
    rod_diameter: float = param(k.ROD_DIAMETER, "m", "piston-rod diameter (the same on both sides)", NONNEGATIVE)
    mass: float = param(k.MOVING_MASS, "kg", "moving mass of piston and load", POSITIVE)
    friction_coefficient: float = param(k.FRICTION_COEFFICIENT, "1",
                                        "Coulomb friction coefficient fc: F_c = fc*mass*gravity (eq 58)", NONNEGATIVE)
    stiction_ratio: float = param(1.0, "1", "break-away force over Coulomb force, F_s/F_c", at_least(1.0))
    viscous_friction: float = param(0.0, "N.s/m", "viscous friction coefficient b", NONNEGATIVE)
    stribeck_velocity: float = param(0.0, "m/s", "Stribeck velocity v_s: sliding friction F_c + (F_s - F_c)*"
                                     "exp(-(|v|/v_s)^delta) + b|v|; 0: none (F_c + b|v|, eq 58)", NONNEGATIVE)
    stribeck_exponent: float = param(2.0, "1", "Stribeck exponent delta (1: Tustin's exponential, 2: Gaussian)",
                                     between(1.0, 10.0))
    gravity: float = param(k.STANDARD_GRAVITY, "m/s2", "acceleration of gravity in F_c = fc*mass*gravity",
                           NONNEGATIVE)
    stroke: float = param(3 * k.INCH, "m", "stroke; the piston moves between -stroke/2 and +stroke/2", POSITIVE)
    chamber_volume_A: float = param(k.CHAMBER_VOLUME, "m3", "oil in chamber A with the piston at mid-stroke (x = 0)",
                                    POSITIVE)
    chamber_volume_B: float = param(k.CHAMBER_VOLUME, "m3", "oil in chamber B with the piston at mid-stroke (x = 0)",
                                    POSITIVE)
    internal_leakage: float = param(0.0, "m3/(s.Pa)", "leakage coefficient from chamber A to B, Cf1 (eq 55-56)",
                                    NONNEGATIVE)
    external_leakage: float = param(0.0, "m3/(s.Pa)", "leakage coefficient from each chamber out, Cf2 (eq 55-56)",
                                    NONNEGATIVE)
    bulk_modulus: float = param(k.BULK_MODULUS, "Pa", "bulk modulus beta of the oil (of the liquid, with air)",
                                POSITIVE)
    air_fraction: float = air_fraction_param()
    polytropic_exponent: float = polytropic_exponent_param()
    atmospheric_pressure: float = atmospheric_pressure_param()
    initial_position: float = param(0.0, "m", "piston position at the start (0: mid-stroke)", FINITE)
    initial_pressure_A: float = param(0.0, "Pa", "chamber A pressure at the start", GAUGE_PRESSURE)
    initial_pressure_B: float = param(0.0, "Pa", "chamber B pressure at the start", GAUGE_PRESSURE)
    cavitation: str = cavitation_param("in each chamber")
    vapour_pressure: float = vapour_pressure_param()

    @property
    def area(self) -> float:
        """[m^2] annular piston area ``pi (Dc^2 - Dr^2) / 4``."""
        return math.pi * (self.bore**2 - self.rod_diameter**2) / 4

    @property
    def coulomb_force(self) -> float:
        """[N] ``F_c = fc m g``."""
        return self.friction_coefficient * self.mass * self.gravity

    @property
    def breakaway_force(self) -> float:
        """[N] ``F_s = stiction_ratio * F_c``."""
        return self.stiction_ratio * self.coulomb_force

    def _cross_checks(self) -> list[Problem]:
        if self.rod_diameter >= self.bore:
            return [Problem("rod_diameter", self.rod_diameter, "m", f"must be less than bore = {self.bore:g} m")]
        found = []
        swept = self.area * self.stroke / 2
        for name in ("chamber_volume_A", "chamber_volume_B"):
            v = getattr(self, name)
            if v <= swept:
                found.append(Problem(name, v, "m3", f"must exceed area*stroke/2 = {swept:.6g} m3, or the chamber "
                                     f"empties before the end of the stroke (stroke = {self.stroke:g} m)"))
        if abs(self.initial_position) > self.stroke / 2:
            found.append(Problem("initial_position", self.initial_position, "m",
                                 f"must lie within +-stroke/2 = +-{self.stroke / 2:g} m"))
        for name in ("initial_pressure_A", "initial_pressure_B"):
            found.extend(below_vapour(self, name, getattr(self, name)))
        return found
