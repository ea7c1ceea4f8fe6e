"""Four-way servovalve, a Q-type component with TLM ports ``A`` and ``B`` and optional ``P`` and ``T``.

Spool (:mod:`models.valve.spool`, an object the valve holds): ``x_v = Ki * i`` with the current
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

Null region and P, T (:mod:`models.valve.edges` and :mod:`models.valve.metering`, Merritt 1967 ch. 5,
where the equations are): a signed ``underlap`` opens all four edges at null (> 0) or closes them
over a dead band (< 0), a ``null_leakage`` is a turbulent leakage opening at every edge, and the
optional ports P and T (unconnected while their ``Zc`` input keeps its start value 0, then the
ideal pressures ``supply_pressure`` and ``tank_pressure``, with ``P.q = T.q = 0``) are states with
the port volumes ``port_volume_P``, ``port_volume_T`` where a line or volume is connected. With a lap, a
leakage, P or T connected, a moving spool, entrained air (:mod:`models.oil`: ``beta`` is then
``beta_e`` at each node's pressure) or cavitation (:mod:`models.cavitation`: each port volume's
liquid state ``s`` read as ``max(s, p_v)``, a cavity below it; a port without volume is refused)
the valve steps by :class:`~models.valve.metering.MeteredPorts`; otherwise by the critical centre's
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
from ..interface import (Model, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from .metering import MeteredPorts
from ..numerics import substeps
from ..oil import air_law
from .spool import valve_spool
from .parameters import ServovalveParameters
from .ports import PortPressures
from ..waves import ArrivingWave

__all__ = ["Servovalve", "ServovalveParameters"]

# The faults of a step that the kernel leaves to Python (_after_kernel): NON_FINITE_INPUT,
# UNCONNECTED, TOO_STIFF (compiled: the enum of servovalve.pxd).
if not cython.compiled:  # compiled: cimported (servovalve.pxd)
    from ..interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON
    from .edges import solve_port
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
        """The spool (:mod:`models.valve.spool`), which gives ``x_v``."""
        self._metering = None
        """The full metering (:class:`~models.valve.metering.MeteredPorts`) or ``None``."""
        self._metered = False
        """Whether the full metering takes the steps (:meth:`_metered_kernel`), as :meth:`start` decides."""
        self._thesis = self.spool.thesis
        self._air = air_law(p)
        self.cavity_volume_A = self.cavity_volume_B = 0.0
        self._ports = PortPressures(self._gain_A, self._gain_B, p.transition_pressure)
        """The port pressures' equations of a step (:mod:`models.valve.ports`)."""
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
        """:meth:`start` with the full metering (:mod:`models.valve.metering`), which :meth:`_metered_kernel`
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
        self._metered = True

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Set the spool, then integrate the port pressures (or solve them, without port volumes)
        over the step, any ``h > 0``; the current is held over it. The full metering (a lap, a
        null leakage, P or T connected, a moving spool, air, cavitation) is :meth:`_metered_kernel`'s.
        A non-finite input, a port with no C-type component connected or orifices too stiff for
        the step are left to :meth:`_after_kernel`, as is a non-finite output or a port below vacuum."""
        if self._metered:
            return self._metered_kernel(h)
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
            self.x_v = self.spool._advance(i, h)[1]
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
        to ``c``: integrated with its volume, or solved without (``gain`` 0)."""
        if gain == 0.0:
            return True, solve_port(c, z, kv, source, 0.0, source, self._ports.dp_t, p0)
        if self._ports._one(gain, p0, source, c0, dc, inv_z, h) < 0:
            return False, p0
        return True, self._ports.p_A

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """Report what the kernel found (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            If an input is not finite, a port has no C-type component connected, the orifices
            are too stiff for the step, or a pressure overflows.
        """
        if code == KERNEL_CHECK:
            if not math.isfinite(self.p_A + self.p_B + self.p_P + self.p_T + self.q_A + self.q_B + self.q_P + self.q_T):
                raise non_finite_outputs(self, t, h)
            note_vacuum(self, t + h)
            return
        if self._fault == NON_FINITE_INPUT:
            raise non_finite_inputs(self, t)
        if self._fault == UNCONNECTED:
            m = self._metering
            require_connected(t, A=self.Zc_A, B=self.Zc_B, **({"P": self.Zc_P} if m and m.connected_P else {}),
                              **({"T": self.Zc_T} if m and m.connected_T else {}))
        ode = self._metering if self._metered else self._ports
        substeps(ode.fault_h, ode.fault_rate)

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
        """The step the full metering takes (:meth:`start` chooses it): :meth:`_metered_kernel`,
        then :meth:`_after_kernel` for what it left (a C caller of :meth:`_kernel` takes the same)."""
        code = self._metered_kernel(h)
        if code != KERNEL_DONE:
            self._after_kernel(code, t, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _metered_kernel(self, h: cython.double) -> cython.int:
        """:meth:`_kernel` with the full metering (a lap, a null leakage, P or T connected, a moving
        spool, entrained air or cavitation): the spool over the step, then the nodes
        (:class:`~models.valve.metering.MeteredPorts`)."""
        i: cython.double = self.i
        cA: cython.double = self.c_A
        zA: cython.double = self.Zc_A
        cB: cython.double = self.c_B
        zB: cython.double = self.Zc_B
        cP: cython.double = self.c_P
        zP: cython.double = self.Zc_P
        cT: cython.double = self.c_T
        zT: cython.double = self.Zc_T
        if not isfinite(i + cA + zA + cB + zB + cP + zP + cT + zT):
            self._fault = NON_FINITE_INPUT
            return KERNEL_PYTHON
        supply: cython.bint = self._metering.connected_P
        tank: cython.bint = self._metering.connected_T
        if not (zA > 0 and zB > 0 and (zP > 0 or not supply) and (zT > 0 or not tank)):
            self._fault = UNCONNECTED
            return KERNEL_PYTHON
        x0, self.x_v = self.spool._advance(i, h)
        ca0, dca, iza = self._wave_A._over_step(cA, zA, h)
        cb0, dcb, izb = self._wave_B._over_step(cB, zB, h)
        cp0: cython.double = 0.0
        dcp: cython.double = 0.0
        izp: cython.double = 0.0
        ct0: cython.double = 0.0
        dct: cython.double = 0.0
        izt: cython.double = 0.0
        if supply:
            cp0, dcp, izp = self._wave_P._over_step(cP, zP, h)
        if tank:
            ct0, dct, izt = self._wave_T._over_step(cT, zT, h)
        self._metering._set_waves((ca0, cb0, cp0, ct0), (dca, dcb, dcp, dct), (iza, izb, izp, izt), (cA, cB, cP, cT),
                                  (zA, zB, zP, zT))
        if self._metering._advance(x0, self.x_v, (self.p_A, self.p_B, self.p_P, self.p_T), h) < 0:
            self._fault = TOO_STIFF
            return KERNEL_PYTHON
        pa, pb, pp, pt = self._metering.pressures
        self.p_A, self.p_B, self.p_P, self.p_T = pa, pb, pp, pt
        self.q_A = (cA - pa) * iza  # q = (c - p)/Zc with the new wave
        self.q_B = (cB - pb) * izb
        if supply:
            self.q_P = (cP - pp) * izp
        if tank:
            self.q_T = (cT - pt) * izt
        if not isfinite(pa + pb + pp + pt + self.q_A + self.q_B + self.q_P + self.q_T):
            return KERNEL_CHECK
        self.cavity_volume_A, self.cavity_volume_B = self._metering._cavity(0), self._metering._cavity(1)
        if (self._newly_below_vacuum(pa, 0) | self._newly_below_vacuum(pb, 1) | self._newly_below_vacuum(pp, 2)
                | self._newly_below_vacuum(pt, 3)):
            return KERNEL_CHECK
        return KERNEL_DONE
