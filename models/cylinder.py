"""Double-rod cylinder with Coulomb or Stribeck friction, stiction, end stops and leakage; Q-type ports A, B.

State: piston position ``x`` (from mid-stroke, positive towards chamber B), velocity ``v``,
chamber pressures ``p_A``, ``p_B``. With the flows ``q_X = (c_X - p_X)/Zc_X`` arriving from the
connected lines (DESIGN section 2) and the chamber volumes ``V_A = V_A0 + A_p x``,
``V_B = V_B0 - A_p x`` (``V_X0``: oil in the chamber at mid-stroke):

    dp_A/dt = beta/V_A * (q_A - A_p v - C_i (p_A - p_B) - C_e p_A)       (eq 55, 65)
    dp_B/dt = beta/V_B * (q_B + A_p v + C_i (p_A - p_B) - C_e p_B)       (eq 56, 66)
    m dv/dt = A_p (p_A - p_B) + F_ext + F_friction                        (eq 57, 63, 68)

``C_i``, ``C_e``: internal (A to B) and external leakage coefficients. With entrained air
(``air_fraction > 0``) ``beta`` is the effective modulus at each chamber's pressure
(:mod:`models.oil`). Friction (eq 58,
``Ff = fc * m * g``): while sliding, ``F_friction = -sign(v) F_c - b v``, or with a Stribeck
velocity ``v_s > 0`` the Stribeck curve ``-sign(v) [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v``
(Armstrong-Helouvry, Dupont and Canudas de Wit 1994, Automatica 30(7)); at rest the piston
sticks while the driving force ``|A_p (p_A - p_B) + F_ext| <= F_s = stiction_ratio * F_c``
and breaks away when it exceeds it. At an end stop (``|x| = stroke/2``) the piston stops
dead (an inelastic stop) and stays until the driving force pulls it away by more than ``F_s``.
The friction law is an object the cylinder holds (:mod:`models.cylinder_friction`); the modes,
the stops and the event location are the cylinder's, whatever the law.

Within a step the arriving waves are interpolated linearly between the values received at the
previous and at this communication point (see :mod:`models.interface`).

The mode changes are located exactly within a step: velocity reversal, arrival at a stop and
break-away are events of the RK4 substep, found by regula falsi on the substep length, and the
integration restarts from the event in the new mode. The friction force is therefore never
integrated across its discontinuity.

Where the thesis is wrong (DESIGN section 6): some of its programs apply ``-Ff`` even at rest,
which drives a resting piston backwards; and its chamber volumes ``(Va/2 - 0.5) + X*Ap``, with
``X`` from 0 to 10 in, go negative after about 1.8 in. Here friction opposes motion and holds a
resting piston, ``x`` is measured from mid-stroke and the parameters are checked so that both
chambers keep oil at both ends of the stroke.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import constants as k
from .cavitation import (atmospheric_pressure_param, below_vapour, cavitation_param, cavity_pressure, lumped_cavity,
                         vapour_pressure_param)
from .cylinder_friction import piston_friction
from .interface import (VACUUM, Model, StepError, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports,
                        q_port, require_connected)
from .numerics import locate_crossing, rk4_step, substeps
from .oil import air_fraction_param, air_law, polytropic_exponent_param
from .parameters import FINITE, GAUGE_PRESSURE, NONNEGATIVE, POSITIVE, Parameters, Problem, at_least, between, param
from .waves import ArrivingWave

EVENT_TOLERANCE = 1e-9
"""Events are located to this fraction of the substep."""
MAX_EVENTS_PER_STEP = 64
"""More mode changes than this within one step means the piston chatters at the friction limit;
the last mode is then kept to the end of the step."""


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


class Cylinder(Model):
    """Double-rod cylinder (see the module docstring)."""

    Parameters = CylinderParameters
    DESCRIPTION = ("Double-rod cylinder with Coulomb or Stribeck friction, stiction, end stops and leakage "
                   "(Q-type ports A, B)")
    INPUTS, OUTPUTS = ports(q_port("A", "chamber A"), q_port("B", "chamber B"))
    INPUTS = INPUTS + (Var("F_ext", "N", "external force on the piston, positive towards chamber B (+x)"),)
    OUTPUTS = OUTPUTS + (
        Var("x", "m", "piston position from mid-stroke, positive towards chamber B"),
        Var("v", "m/s", "piston velocity"),
        Var("F_friction", "N", "friction force on the piston (static friction while stuck)"),
        Var("cavity_volume_A", "m3", "volume of the vapour cavity in chamber A (cavitation 'dvcm'; else 0)"),
        Var("cavity_volume_B", "m3", "volume of the vapour cavity in chamber B (cavitation 'dvcm'; else 0)"),
    )

    def __init__(self, params: CylinderParameters):
        """Set the piston at rest (stuck) at its initial position and pressures.

        Parameters
        ----------
        params : CylinderParameters
            The cylinder's and load's parameters.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule, e.g. a chamber that would empty within the stroke.
        """
        super().__init__(params)
        p = self.params
        self.x = float(p.initial_position)
        self.v = 0.0
        self.p_A = float(p.initial_pressure_A)
        self.p_B = float(p.initial_pressure_B)
        self.q_A = self.q_B = 0.0
        self.F_friction = 0.0
        self.stuck = True
        self.direction = 0.0
        self.x_max = p.stroke / 2
        self.x_min = -self.x_max
        self._wave_A, self._wave_B = ArrivingWave(), ArrivingWave()
        self.friction = piston_friction(p)
        """The friction law of the piston (:mod:`models.cylinder_friction`)."""
        self._air = air_law(p)
        """The oil's bulk modulus law with entrained air, or ``None`` (constant ``bulk_modulus``)."""
        self._mechanics = (p.area, p.mass, p.bulk_modulus, p.internal_leakage, p.external_leakage,
                           p.chamber_volume_A, p.chamber_volume_B)
        self._floor = cavity_pressure(p)
        """[Pa] the chambers' vapour pressure (gauge) with cavitation on, else ``None``."""
        if self._floor is not None:  # the oil's modulus in a cavitating chamber, for its cavity's volume
            self._cavity_stiffness = p.bulk_modulus if self._air is None else self._air(self._floor)
        self._s_A, self._s_B = self.p_A, self.p_B  # the liquid states: the pressures while no cavity is open
        self.cavity_volume_A = self.cavity_volume_B = 0.0

    def start(self, t0: float) -> None:
        """Port flows from the waves at ``t0`` and the initial chamber pressures.

        Parameters
        ----------
        t0 : float
            [s] the start time, whose waves ``c_A``, ``c_B`` the master has set.
        """
        self.q_A = self._wave_A.start(self.c_A, self.Zc_A, self.p_A)
        self.q_B = self._wave_B.start(self.c_B, self.Zc_B, self.p_B)

    def step(self, t: float, h: float) -> None:
        """Integrate piston and chambers from ``t`` to ``t + h``, locating every mode change.

        Parameters
        ----------
        t : float
            [s] time at the start of the step.
        h : float
            [s] the step, any length > 0 (the RK4 substeps follow the stiffness).

        Raises
        ------
        StepError
            If an input is not finite, a port has no C-type component connected (``Zc <= 0``),
            the dynamics are too fast for the step, or the state overflows.
        """
        cA, zA, cB, zB, F_ext = self.c_A, self.Zc_A, self.c_B, self.Zc_B, self.F_ext
        if not math.isfinite(cA + zA + cB + zB + F_ext):
            raise non_finite_inputs(self, t)
        if not (zA > 0 and zB > 0):  # the call only where a port is unconnected (hot path)
            require_connected(t, A=zA, B=zB)
        wave_a = self._wave_A.over_step(cA, zA, h)
        wave_b = self._wave_B.over_step(cB, zB, h)
        rhs_for, margin, rate, drive = self._dynamics(wave_a, wave_b, F_ext)
        y, stuck, d = self._integrate(rhs_for, margin, rate, drive, h)
        if not all(math.isfinite(value) for value in y):
            raise StepError(f"the cylinder state became non-finite at t = {t + h:.9g} s: x = {y[0]}, v = {y[1]}, "
                            f"A.p = {y[2]}, B.p = {y[3]}")
        self.x, self.v, self._s_A, self._s_B = y
        if self._floor is None:
            self.p_A, self.p_B = pa, pb = y[2], y[3]
        else:
            pa, pb = self._cavities(y)
        self.stuck, self.direction = stuck, d
        self.F_friction = self.friction.force(stuck, drive(y), y[1], d)
        self.q_A = qa = (cA - pa) * wave_a[2]  # q = (c - p)/Zc with the new wave
        self.q_B = qb = (cB - pb) * wave_b[2]
        if not math.isfinite(qa + qb + self.F_friction):
            raise non_finite_outputs(self, t, h)
        if pa < VACUUM or pb < VACUUM:
            note_vacuum(self, t + h)

    def _cavities(self, y) -> tuple[float, float]:
        """The chamber pressures ``max(s, p_v)`` of the state ``y``, and the cavity volumes
        (:func:`models.cavitation.lumped_cavity`, at the chambers' volumes now)."""
        ap, va0, vb0, floor, beta = self._mechanics[0], *self._mechanics[5:], self._floor, self._cavity_stiffness
        self.p_A, self.p_B = max(y[2], floor), max(y[3], floor)
        self.cavity_volume_A = lumped_cavity(va0 + ap * y[0], y[2], floor, beta)
        self.cavity_volume_B = lumped_cavity(vb0 - ap * y[0], y[3], floor, beta)
        return self.p_A, self.p_B

    def _dynamics(self, wave_a: tuple[float, float, float], wave_b: tuple[float, float, float], F_ext: float):
        """The equations of the step: ``(rhs_for, margin, rate, drive)`` as closures over plain
        numbers, with the waves ``(c0, dc, 1/Zc)`` of each port and the external force held."""
        ap, m, beta, ci, ce, va0, vb0 = self._mechanics
        air, floor = self._air, self._floor
        fs, b, sliding = self.friction.breakaway_force, self.friction.damping, self.friction.sliding
        (ca0, dca, inv_za), (cb0, dcb, inv_zb) = wave_a, wave_b
        x_min, x_max = self.x_min, self.x_max
        inv_m = 1.0 / m

        def rhs_for(moving, d):
            """The state derivative while sliding in direction ``d``, or stuck (v = 0)."""
            net = sliding(d) if moving else None

            def rhs(s, y):
                x, v, pa, pb = y
                if floor is not None:  # the liquid states s -> the pressures (models.cavitation)
                    pa, pb = max(pa, floor), max(pb, floor)
                leak = ci * (pa - pb)
                if air is None:
                    ka = kb = beta
                else:
                    ka, kb = air(pa), air(pb)
                dpa = ka / (va0 + ap * x) * ((ca0 + dca * s - pa) * inv_za - ap * v - leak - ce * pa)
                dpb = kb / (vb0 - ap * x) * ((cb0 + dcb * s - pb) * inv_zb + ap * v + leak - ce * pb)
                acc = net(ap * (pa - pb) + F_ext, v) * inv_m if moving else 0.0
                return [v, acc, dpa, dpb]
            return rhs

        def margin(y):
            """How far the driving force exceeds break-away (> 0: the piston moves)."""
            drive = ap * (y[2] - y[3]) + F_ext if floor is None else ap * (max(y[2], floor) - max(y[3], floor)) + F_ext
            if y[0] >= x_max:
                return -drive - fs
            if y[0] <= x_min:
                return drive - fs
            return abs(drive) - fs

        def rate(y):  # beta bounds the modulus with air too (models.oil)
            va, vb = va0 + ap * y[0], vb0 - ap * y[0]
            hydraulic = beta / min(va, vb) * (max(inv_za, inv_zb) + 2 * ci + ce)
            mechanical = math.sqrt(beta * ap * ap * (1 / va + 1 / vb) / m) + b / m
            return max(hydraulic, mechanical)

        def drive(y):
            if floor is None:
                return ap * (y[2] - y[3]) + F_ext
            return ap * (max(y[2], floor) - max(y[3], floor)) + F_ext
        return rhs_for, margin, rate, drive

    def _integrate(self, rhs_for, margin, rate, drive, h: float):
        """``(y, stuck, direction)`` at the end of the step: RK4 substeps from the state now,
        restarted at each mode change (:meth:`_event`), at most ``MAX_EVENTS_PER_STEP`` of them."""
        y = [self.x, self.v, self._s_A, self._s_B]
        stuck, d = self.stuck, self.direction
        elapsed, remaining = 0.0, h
        events = 0
        while remaining > 0.0:
            if stuck and events < MAX_EVENTS_PER_STEP and margin(y) > 0.0:
                stuck, d = False, math.copysign(1.0, drive(y))
            f = rhs_for(not stuck, d)
            n = substeps(remaining, rate(y))
            tau = remaining if n == 1 else remaining / n
            y1 = rk4_step(f, elapsed, y, tau)
            if events < MAX_EVENTS_PER_STEP:
                event = self._event(f, elapsed, y, y1, tau, stuck, d, margin)
                if event is not None:
                    s, y, stuck = event
                    if not stuck:  # break-away: in the direction of the driving force
                        d = math.copysign(1.0, drive(y))
                    elapsed += s
                    remaining = h - elapsed
                    events += 1
                    continue
            y = y1
            elapsed += tau
            remaining = h - elapsed if n > 1 else 0.0
        return y, stuck, d

    def _event(self, f, s0, y, y1, tau, stuck, d, margin):
        """``(s, state after the event, stuck)`` for the first mode change within the substep
        ``y -> y1`` from ``s0`` of length ``tau``, or ``None`` if the mode holds throughout."""
        tol = EVENT_TOLERANCE * tau

        def at(s):
            return rk4_step(f, s0, y, s)

        if stuck:
            g1 = margin(y1)
            if g1 <= 0.0:
                return None
            s = locate_crossing(lambda s: margin(at(s)), 0.0, tau, margin(y), g1, tol)
            return s, at(s), False       # break-away: slides from the next substep on

        limit = self.x_max if d > 0 else self.x_min
        candidates = []
        if d * y1[1] <= 0.0:              # velocity reaches zero
            candidates.append((locate_crossing(lambda s: d * at(s)[1], 0.0, tau, d * y[1], d * y1[1], tol), False))
        if d * (limit - y1[0]) <= 0.0:    # end stop reached
            candidates.append((locate_crossing(lambda s: d * (limit - at(s)[0]), 0.0, tau, d * (limit - y[0]),
                                               d * (limit - y1[0]), tol), True))
        if not candidates:
            return None
        s, at_stop = min(candidates)
        state = at(s)
        state[1] = 0.0
        if at_stop:
            state[0] = limit
        return s, state, True
