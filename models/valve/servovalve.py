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

import cython
from cython.cimports.libc.math import fabs, isfinite

from ..cavitation import cavity_pressure
from ..interface import (VACUUM, Model, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from .metering import P, T, MeteredPorts, solve_port
from ..numerics import substeps
from ..oil import air_law
from .spool import valve_spool
from .parameters import ServovalveParameters
from .ports import PortPressures
from ..waves import ArrivingWave

__all__ = ["Servovalve", "ServovalveParameters"]

# The faults of a step that the kernel leaves to Python (_after_kernel): NON_FINITE_INPUT,
# UNCONNECTED, TOO_STIFF (compiled: the enum of valve.pxd).
if not cython.compiled:  # compiled: cimported (servovalve.pxd)
    from ..interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON
    NON_FINITE_INPUT, UNCONNECTED, TOO_STIFF = 1, 2, 3


@cython.cclass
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
        self._metered = False
        """Whether the full metering takes the steps (:meth:`_metered_step`), as :meth:`start` decides."""
        self._thesis = self.spool.thesis
        self._air = air_law(p)
        self.cavity_volume_A = self.cavity_volume_B = 0.0
        self._ports = PortPressures(self._gain_A, self._gain_B, p.transition_pressure)
        """The port pressures' equations of a step (:mod:`models.valve_ports`)."""
        self._rated, self._ki, self._supply, self._tank = p.rated_current, p.spool_gain, p.supply_pressure, p.tank_pressure
        self._cdw, self._root = p.discharge_coefficient * p.orifice_width, math.sqrt(2 / p.density)
        self._fault = 0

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
            self._metering, self._metered = None, False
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
        self.step = self._metered_step  # (a C caller of the kernel finds _metered and takes it too)
        self._metered = True

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Set the spool, then integrate the port pressures (or solve them, without port volumes)
        over the step, any ``h > 0``; the current is held over it. The full metering (a lap, a
        null leakage, P or T connected, a moving spool, air, cavitation) is :meth:`_metered_step`'s;
        a spool with a null bias or hysteresis and a port without volume take Python (the GIL)
        for their part. A non-finite input, a port with no C-type component connected or orifices
        too stiff for the step are left to :meth:`_after_kernel`, as is a non-finite output or a
        port below vacuum."""
        if self._metered:
            return KERNEL_PYTHON
        i: cython.double = self.i
        cA: cython.double = self.c_A
        zA: cython.double = self.Zc_A
        cB: cython.double = self.c_B
        zB: cython.double = self.Zc_B
        if not isfinite(i + cA + zA + cB + zB):
            self._fault = NON_FINITE_INPUT
            return KERNEL_PYTHON
        if not (zA > 0 and zB > 0):
            self._fault = UNCONNECTED
            return KERNEL_PYTHON
        ca0, dca, iza = self._wave_A._over_step(cA, zA, h)
        cb0, dcb, izb = self._wave_B._over_step(cB, zB, h)
        kv: cython.double
        forward: cython.bint
        if self._thesis:  # x_v = Ki clip(i) in the valve's original arithmetic (thesis_flow_coefficient)
            if self._rated < i:
                i = self._rated
            if -self._rated > i:
                i = -self._rated
            self.x_v = self._ki * i
            kv = self._cdw * self._ki * (fabs(i) if fabs(i) < self._rated else self._rated) * self._root
            forward = i >= 0
        else:  # a static spool with a null bias or hysteresis
            with cython.gil:
                self.x_v = self.spool.advance(i, h)[1]
            kv = self._cdw * fabs(self.x_v) * self._root  # flow_coefficient
            forward = self.x_v >= 0
        # The spool connects A to supply and B to tank for x_v >= 0, the other way round for x_v < 0.
        sa: cython.double = self._supply if forward else self._tank
        sb: cython.double = self._tank if forward else self._supply
        self._ports._set(kv, sa, sb, ca0, dca, iza, cb0, dcb, izb)
        if not self._port_pressures(kv, sa, sb, h):
            self._fault = TOO_STIFF
            return KERNEL_PYTHON
        pa: cython.double = self.p_A
        pb: cython.double = self.p_B
        self.q_A = (cA - pa) * iza  # q = (c - p)/Zc with the new wave
        self.q_B = (cB - pb) * izb
        if not isfinite(pa + pb + self.q_A + self.q_B) or (self._newly_below_vacuum(pa, 0) | self._newly_below_vacuum(pb, 1)):
            return KERNEL_CHECK
        return KERNEL_DONE

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _port_pressures(self, kv: cython.double, sa: cython.double, sb: cython.double,
                        h: cython.double) -> cython.bint:
        """``p_A``, ``p_B`` at the end of the step: integrated together where both have a volume,
        else each on its own (:meth:`_port_pressure`); false where too stiff for the step."""
        if self._gain_A and self._gain_B:
            if self._ports._both(self.p_A, self.p_B, h) < 0:
                return False
            self.p_A, self.p_B = self._ports.p_A, self._ports.p_B
            return True
        ok: cython.bint
        ok, self.p_A = self._port_pressure(self._gain_A, self.p_A, sa, self.c_A, self.Zc_A, self._ports.ca0,
                                           self._ports.dca, self._ports.iza, kv, h)
        if not ok:
            return False
        ok, self.p_B = self._port_pressure(self._gain_B, self.p_B, sb, self.c_B, self.Zc_B, self._ports.cb0,
                                           self._ports.dcb, self._ports.izb, kv, h)
        return ok

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _port_pressure(self, gain: cython.double, p0: cython.double, source: cython.double, c: cython.double,
                       z: cython.double, c0: cython.double, dc: cython.double, inv_z: cython.double,
                       kv: cython.double, h: cython.double) -> tuple[cython.bint, cython.double]:
        """One port's pressure at the end of the step from ``p0``, the wave ``c0 + dc s`` going
        to ``c``: integrated with its volume, or solved without (``gain`` 0, with the GIL)."""
        if gain == 0.0:
            with cython.gil:
                return True, solve_port(c, z, kv, source, 0.0, source, self._ports.dp_t, p0)
        if self._ports._one(gain, p0, source, c0, dc, inv_z, h) < 0:
            return False, p0
        return True, self._ports.p_A

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """The full metering's step, or report what the kernel found (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            If an input is not finite, a port has no C-type component connected, the orifices
            are too stiff for the step, or a pressure overflows.
        """
        if self._metered:
            self._metered_step(t, h)
            return
        if code == KERNEL_CHECK:
            if not math.isfinite(self.p_A + self.p_B + self.q_A + self.q_B):
                raise non_finite_outputs(self, t, h)
            note_vacuum(self, t + h)
            return
        if self._fault == NON_FINITE_INPUT:
            raise non_finite_inputs(self, t)
        if self._fault == UNCONNECTED:
            require_connected(t, A=self.Zc_A, B=self.Zc_B)
        substeps(self._ports.fault_h, self._ports.fault_rate)

    def _kernel_variables(self) -> dict[str, int]:
        return {"i": cython.cast(cython.Py_ssize_t, cython.address(self.i)),
                "c_A": cython.cast(cython.Py_ssize_t, cython.address(self.c_A)),
                "Zc_A": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_A)),
                "c_B": cython.cast(cython.Py_ssize_t, cython.address(self.c_B)),
                "Zc_B": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_B)),
                "c_P": cython.cast(cython.Py_ssize_t, cython.address(self.c_P)),
                "Zc_P": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_P)),
                "c_T": cython.cast(cython.Py_ssize_t, cython.address(self.c_T)),
                "Zc_T": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_T)),
                "p_A": cython.cast(cython.Py_ssize_t, cython.address(self.p_A)),
                "q_A": cython.cast(cython.Py_ssize_t, cython.address(self.q_A)),
                "p_B": cython.cast(cython.Py_ssize_t, cython.address(self.p_B)),
                "q_B": cython.cast(cython.Py_ssize_t, cython.address(self.q_B)),
                "p_P": cython.cast(cython.Py_ssize_t, cython.address(self.p_P)),
                "q_P": cython.cast(cython.Py_ssize_t, cython.address(self.q_P)),
                "p_T": cython.cast(cython.Py_ssize_t, cython.address(self.p_T)),
                "q_T": cython.cast(cython.Py_ssize_t, cython.address(self.q_T)),
                "x_v": cython.cast(cython.Py_ssize_t, cython.address(self.x_v)),
                "cavity_volume_A": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume_A)),
                "cavity_volume_B": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume_B))}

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
