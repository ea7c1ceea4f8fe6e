"""Four-way servovalve, a Q-type component with TLM ports ``A`` and ``B`` and optional ``P`` and ``T``.

Spool (:mod:`models.spool`, an object the valve holds): ``x_v = Ki * i`` with the current
clipped at the rated current, at once (``spool_dynamics: static``, the thesis), or through a
first- or second-order term to a hard stop at ``spool_stroke``; a ``null_bias`` centres it and a
play of width ``hysteresis`` lies between current and spool. A spool that moves within the step
is linear between its exact positions at the step's start and end. The thesis's spool keeps the
valve's original arithmetic, ``K = Cd w Ki |i| sqrt(2/rho)`` in that order, bit for bit.

Metering, critical centre (thesis eq 51-54, made symmetric in the sign of ``x_v``; the default):
the spool opens P->A and B->T for ``x_v > 0`` and P->B and A->T for ``x_v < 0``, each orifice
passing

    q = Cd * w * |x_v| * sqrt(2 dp / rho)          (regularised near dp = 0, see numerics)

so the flow from the valve's internals into port ``X`` is ``Q_X = K f(P_X - p_X)`` where
``P_X`` is the supply pressure ``Ps`` or the tank pressure ``Pt`` the spool connects ``X`` to.

Null region and P, T (:mod:`models.metering`, Merritt 1967 ch. 5, where the equations are): a
signed ``underlap`` opens all four edges at null (> 0) or closes them over a dead band (< 0), a
``null_leakage`` is a turbulent leakage opening at every edge, and the optional ports P and T
(unconnected while their ``Zc`` input keeps its start value 0, then the ideal pressures
``supply_pressure`` and ``tank_pressure``, with ``P.q = T.q = 0``) are states with the port
volumes ``port_volume_P``, ``port_volume_T`` where a line or volume is connected. With a lap, a
leakage, P or T connected, a moving spool, entrained air (:mod:`models.oil`: ``beta`` is then
``beta_e`` at each node's pressure) or cavitation (:mod:`models.cavitation`: each port volume's
liquid state ``s`` read as ``max(s, p_v)``, a cavity below it; a port without volume is refused)
the valve steps by :class:`~models.metering.MeteredPorts`; otherwise by the critical centre's
own code, unchanged.

Ports: A and B are Q-type TLM ports. With a port volume ``V_X > 0`` (the thesis's 0.5 in^3,
Appendix E) the port pressure is a state,

    dp_X/dt = beta / V_X * (Q_X(p_X) + q_X),      q_X = (c_X - p_X) / Zc_X,

where ``q_X`` is the flow arriving from the connected line (DESIGN section 2: ``p = c - Zc q``).
With ``V_X = 0`` the pressure is algebraic: ``p_X = c_X + Zc_X * Q_X(p_X)``, solved by Newton's
method (the left side minus the right is strictly increasing in ``p_X``).

Within a step the arriving wave is interpolated linearly between the value received at the
previous communication point, which arrives at the step's start, and the new one, which arrives
at its end (see :mod:`models.interface`); at the end of the step ``p = c - Zc q`` holds exactly
with the new wave, as the MOC boundary condition requires.

Where the thesis is wrong (DESIGN section 6): its negative-current branch,
``Qd1 := Cd1*sqrt(P5-P1)`` with a ramp in ``time-0.2``, is not a valve; here the valve is
symmetric, so ``-i`` drives the piston the other way at the same speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import constants as k
from .cavitation import (atmospheric_pressure_param, below_vapour, cavitation_param, cavity_pressure,
                         vapour_pressure_param)
from .interface import (VACUUM, Model, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from .metering import P, T, Edges, MeteredPorts, solve_port
from .numerics import integrate, orifice_conductance, orifice_flow
from .oil import air_fraction_param, air_law, polytropic_exponent_param
from .parameters import FINITE, GAUGE_PRESSURE, NONNEGATIVE, POSITIVE, Parameters, Problem, one_of, param
from .spool import SPOOL_DYNAMICS, valve_spool
from .waves import ArrivingWave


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
        """The four metering edges of the full metering (:mod:`models.metering`).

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


class Servovalve(Model):
    """Four-way servovalve (see the module docstring)."""

    Parameters = ServovalveParameters
    DESCRIPTION = ("Four-way servovalve: critical, under- or overlapped, null leakage; spool static or first/second "
                   "order with a stroke limit, null bias and hysteresis (Q-type TLM ports A and B; P and T optional)")
    INPUTS, OUTPUTS = ports(q_port("A", "port A"), q_port("B", "port B"),
                            q_port("P", "port P (supply)", "the ideal supply_pressure"),
                            q_port("T", "port T (tank)", "the ideal tank_pressure"))
    INPUTS = (Var("i", "A", "valve current (positive opens P->A and B->T)"),) + INPUTS
    OUTPUTS = OUTPUTS + (
        Var("x_v", "m", "spool displacement"),
        Var("cavity_volume_A", "m3", "volume of the vapour cavity at port A (cavitation 'dvcm'; else 0)"),
        Var("cavity_volume_B", "m3", "volume of the vapour cavity at port B (cavitation 'dvcm'; else 0)"),
    )

    def __init__(self, params: ServovalveParameters):
        """Set the ports at their initial pressures, the spool centred.

        Parameters
        ----------
        params : ServovalveParameters
            The valve's parameters.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule, e.g. a supply pressure not above the tank's.
        """
        super().__init__(params)
        p = self.params
        self.p_A = float(p.initial_pressure_A)
        self.p_B = float(p.initial_pressure_B)
        self.q_A = self.q_B = 0.0
        self.p_P, self.p_T = float(p.supply_pressure), float(p.tank_pressure)  # unconnected: ideal, no flow
        self.q_P = self.q_T = 0.0
        self.x_v = 0.0
        self._gain_A = p.bulk_modulus / p.port_volume_A if p.port_volume_A > 0 else 0.0
        self._gain_B = p.bulk_modulus / p.port_volume_B if p.port_volume_B > 0 else 0.0
        self._wave_A, self._wave_B = ArrivingWave(), ArrivingWave()
        self.spool = valve_spool(p)
        """The spool (:mod:`models.spool`), which gives ``x_v``."""
        self._metering: MeteredPorts | None = None
        self._thesis = self.spool.thesis
        self._air = air_law(p)
        self.cavity_volume_A = self.cavity_volume_B = 0.0

    def start(self, t0: float) -> None:
        """Port flows (and pressures of ports without volume) from the waves at ``t0``; whether P
        and T are connected (their ``Zc`` then), which with the lap and leakage chooses the step.

        Parameters
        ----------
        t0 : float
            [s] the start time; the current and waves are those held then.
        """
        p = self.params
        supply, tank = self.Zc_P > 0, self.Zc_T > 0
        if (supply or tank or p.underlap or p.null_leakage or self.spool.moving or self._air is not None
                or p.cavitation != "none"):
            self._start_metered(supply, tank)
            return
        if self._metering is not None:  # started before with the full metering
            del self.step
            self._metering = None
        if self.spool.thesis:
            kv, forward = p.thesis_flow_coefficient(self.i), self.i >= 0
        else:
            self.x_v = x = self.spool.start(self.i)
            kv, forward = p.flow_coefficient(x), x >= 0
        sa, sb = (p.supply_pressure, p.tank_pressure) if forward else (p.tank_pressure, p.supply_pressure)
        if not self._gain_A:
            self.p_A = solve_port(self.c_A, self.Zc_A, kv, sa, 0.0, sa, p.transition_pressure, self.p_A)
        if not self._gain_B:
            self.p_B = solve_port(self.c_B, self.Zc_B, kv, sb, 0.0, sb, p.transition_pressure, self.p_B)
        self.q_A = self._wave_A.start(self.c_A, self.Zc_A, self.p_A)
        self.q_B = self._wave_B.start(self.c_B, self.Zc_B, self.p_B)

    def _start_metered(self, supply: bool, tank: bool) -> None:
        """:meth:`start` with the full metering (:mod:`models.metering`), which :meth:`_metered_step`
        then takes: P (T) a state with its port volume where connected, else the ideal pressure."""
        p = self.params
        volumes = (p.port_volume_A, p.port_volume_B, p.port_volume_P if supply else None,
                   p.port_volume_T if tank else None)
        self._metering = MeteredPorts(p.edges(), volumes, p.bulk_modulus, self._air, cavity_pressure(p))
        self._wave_P, self._wave_T = ArrivingWave(), ArrivingWave()
        self.x_v = self.spool.start(self.i)
        self.p_A, self.p_B, self.p_P, self.p_T = self._metering.start(
            self.x_v, [self.p_A, self.p_B, self.p_P, self.p_T], [self.c_A, self.c_B],
            [self.Zc_A, self.Zc_B])
        self.q_A = self._wave_A.start(self.c_A, self.Zc_A, self.p_A)
        self.q_B = self._wave_B.start(self.c_B, self.Zc_B, self.p_B)
        if supply:
            self.q_P = self._wave_P.start(self.c_P, self.Zc_P, self.p_P)
        if tank:
            self.q_T = self._wave_T.start(self.c_T, self.Zc_T, self.p_T)
        self.step = self._metered_step

    def step(self, t: float, h: float) -> None:
        """Move the spool, then integrate the port pressures (or solve them, without port volumes)
        over the step.

        Parameters
        ----------
        t : float
            [s] the step's start.
        h : float
            [s] the step, any length > 0; the current is held over it.

        Raises
        ------
        StepError
            If an input is not finite, a port has no C-type component connected, the orifices
            are too stiff for the step, or a pressure overflows.
        """
        i, cA, zA, cB, zB = self.i, self.c_A, self.Zc_A, self.c_B, self.Zc_B
        if not math.isfinite(i + cA + zA + cB + zB):
            raise non_finite_inputs(self, t)
        if not (zA > 0 and zB > 0):  # the call only where a port is unconnected (hot path)
            require_connected(t, A=zA, B=zB)
        p = self.params
        wave_a = ca0, dca, iza = self._wave_A.over_step(cA, zA, h)
        wave_b = cb0, dcb, izb = self._wave_B.over_step(cB, zB, h)
        # a static spool, x_v set at the step's start (a moving one takes _metered_step)
        if self._thesis:  # x_v = Ki clip(i) in the valve's original arithmetic
            i = max(-p.rated_current, min(p.rated_current, i))
            self.x_v = p.spool_gain * i
            kv, forward = p.thesis_flow_coefficient(i), i >= 0
        else:  # a static spool with a null bias or hysteresis
            self.x_v = x = self.spool.advance(i, h)[1]
            kv, forward = p.flow_coefficient(x), x >= 0
        # The spool connects A to supply and B to tank for x_v >= 0, the other way round for x_v < 0.
        sa, sb = (p.supply_pressure, p.tank_pressure) if forward else (p.tank_pressure, p.supply_pressure)
        dp_t = p.transition_pressure
        ga, gb = self._gain_A, self._gain_B
        if ga and gb:
            def rhs(s, y):
                pa, pb = y
                return [ga * (orifice_flow(kv, sa - pa, dp_t) + (ca0 + dca * s - pa) * iza),
                        gb * (orifice_flow(kv, sb - pb, dp_t) + (cb0 + dcb * s - pb) * izb)]

            def rate(y):
                return max(ga * (orifice_conductance(kv, sa - y[0], dp_t) + iza),
                           gb * (orifice_conductance(kv, sb - y[1], dp_t) + izb))

            self.p_A, self.p_B = integrate(rhs, rate, [self.p_A, self.p_B], h)
        else:
            self.p_A = self._port_pressure(self.p_A, wave_a, cA, zA, sa, kv, ga, h)
            self.p_B = self._port_pressure(self.p_B, wave_b, cB, zB, sb, kv, gb, h)
        pa, pb = self.p_A, self.p_B
        self.q_A = qa = (cA - pa) * iza  # q = (c - p)/Zc with the new wave
        self.q_B = qb = (cB - pb) * izb
        if not math.isfinite(pa + pb + qa + qb):
            raise non_finite_outputs(self, t, h)
        if pa < VACUUM or pb < VACUUM:
            note_vacuum(self, t + h)

    def _metered_step(self, t: float, h: float) -> None:
        """:meth:`step` with the full metering (a lap, a null leakage, P or T connected, a moving
        spool, entrained air or cavitation)."""
        m = self._metering
        i, cA, zA, cB, zB, cP, zP, cT, zT = (self.i, self.c_A, self.Zc_A, self.c_B, self.Zc_B, self.c_P, self.Zc_P,
                                             self.c_T, self.Zc_T)
        if not math.isfinite(i + cA + zA + cB + zB + cP + zP + cT + zT):
            raise non_finite_inputs(self, t)
        supply, tank = m.gains[P] is not None, m.gains[T] is not None
        if not (zA > 0 and zB > 0 and (zP > 0 or not supply) and (zT > 0 or not tank)):
            require_connected(t, A=zA, B=zB, **({"P": zP} if supply else {}), **({"T": zT} if tank else {}))
        x0, self.x_v = self.spool.advance(i, h)
        ramps = (self._wave_A.over_step(cA, zA, h), self._wave_B.over_step(cB, zB, h),
                 self._wave_P.over_step(cP, zP, h) if supply else None,
                 self._wave_T.over_step(cT, zT, h) if tank else None)
        pa, pb, pp, pt = m.advance(x0, self.x_v, [self.p_A, self.p_B, self.p_P, self.p_T], ramps, [cA, cB, cP, cT],
                                   [zA, zB, zP, zT], h)
        self.p_A, self.p_B, self.p_P, self.p_T = pa, pb, pp, pt
        self.q_A = (cA - pa) * ramps[0][2]  # q = (c - p)/Zc with the new wave
        self.q_B = (cB - pb) * ramps[1][2]
        if supply:
            self.q_P = (cP - pp) * ramps[P][2]
        if tank:
            self.q_T = (cT - pt) * ramps[T][2]
        if not math.isfinite(pa + pb + pp + pt + self.q_A + self.q_B + self.q_P + self.q_T):
            raise non_finite_outputs(self, t, h)
        if m.floor is not None:
            self.cavity_volume_A, self.cavity_volume_B = m.cavity(0), m.cavity(1)
        if min(pa, pb, pp, pt) < VACUUM:
            note_vacuum(self, t + h)

    def _port_pressure(self, p0: float, wave: tuple[float, float, float], c: float, z: float, source: float,
                       kv: float, gain: float, h: float) -> float:
        """One port's pressure at the end of the step, from ``p0``, the wave ``c0 + dc s`` going to
        ``c`` (``wave`` is ``(c0, dc, 1/z)`` of :meth:`ArrivingWave.over_step`)."""
        dp_t = self.params.transition_pressure
        if gain == 0.0:
            return solve_port(c, z, kv, source, 0.0, source, dp_t, p0)
        c0, dc, inv_z = wave

        def rhs(s, y):
            return [gain * (orifice_flow(kv, source - y[0], dp_t) + (c0 + dc * s - y[0]) * inv_z)]

        def rate(y):
            return gain * (orifice_conductance(kv, source - y[0], dp_t) + inv_z)

        return integrate(rhs, rate, [p0], h)[0]

