"""The pressures of a servovalve's ports A and B over one step (without the full metering).

With the spool set for the step (flow coefficient ``K``, port A open to the source ``s_A``, port
B to ``s_B``), a port with oil volume ``V`` (``gain = beta/V``) integrates

    dp/dt = gain * (K dp/(dp^2 + dp_t^2)^(1/4) + (c0 + dc s - p)/Zc),   dp = s_X - p,

the regularised orifice (:func:`models.numerics.orifice_flow`) and the flow from the connected
line with its wave interpolated over the step (:mod:`models.interface`). Both ports with a
volume are integrated together, a single one alone; RK4 substeps follow the stiffness
(:func:`models.numerics.substeps`), as :func:`models.numerics.integrate` does. Compiled it runs
without Python (:mod:`models._compiled`).
"""

from __future__ import annotations

import cython

from ..numerics import MAX_SUBSTEPS

if not cython.compiled:  # compiled: cimported (ports.pxd)
    from ..numerics import orifice_conductance, orifice_flow, substep_count

_MAX_SUBSTEPS = MAX_SUBSTEPS  # a C int compiled (ports.pxd)


@cython.cclass
class PortPressures:
    """The port equations of one step (module docstring), with their integration.

    Parameters
    ----------
    gain_A, gain_B : float
        [Pa/m^3] ``beta/V`` of each port; 0 for a port without volume (not integrated here).
    transition_pressure : float
        [Pa] ``dp_t`` of the regularised orifice.

    Attributes
    ----------
    p_A, p_B : float
        [Pa] the pressures at the end of the last integration.
    fault_h, fault_rate : float
        [s], [1/s] where an integration failed: the rest of the step and the rate that needs more
        substeps than allowed.
    """

    def __init__(self, gain_A: float, gain_B: float, transition_pressure: float):
        self.ga, self.gb, self.dp_t = gain_A, gain_B, transition_pressure
        self.both = True

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _set(self, kv: cython.double, sa: cython.double, sb: cython.double, ca0: cython.double,
             dca: cython.double, iza: cython.double, cb0: cython.double, dcb: cython.double,
             izb: cython.double) -> cython.void:
        """Hold the step's flow coefficient, sources and waves ``(c0, dc, 1/Zc)`` of both ports."""
        self.kv, self.sa, self.sb = kv, sa, sb
        self.ca0, self.dca, self.iza = ca0, dca, iza
        self.cb0, self.dcb, self.izb = cb0, dcb, izb

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rhs(self, s: cython.double, pa: cython.double, pb: cython.double) -> tuple[cython.double, cython.double]:
        """The derivatives of the ports integrated: both, or A alone (``both`` false: ``pa`` is
        the port's, with A's waves and gain set to it)."""
        da: cython.double = self.ga * (orifice_flow(self.kv, self.sa - pa, self.dp_t) + (self.ca0 + self.dca * s - pa)
                                       * self.iza)
        db: cython.double = 0.0
        if self.both:
            db = self.gb * (orifice_flow(self.kv, self.sb - pb, self.dp_t) + (self.cb0 + self.dcb * s - pb) * self.izb)
        return (da, db)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rate(self, pa: cython.double, pb: cython.double) -> cython.double:
        """[1/s] the fastest rate: each port's gain times its orifice's and line's conductance."""
        ra: cython.double = self.ga * (orifice_conductance(self.kv, self.sa - pa, self.dp_t) + self.iza)
        if not self.both:
            return ra
        rb: cython.double = self.gb * (orifice_conductance(self.kv, self.sb - pb, self.dp_t) + self.izb)
        return rb if rb > ra else ra

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rk4(self, s: cython.double, pa: cython.double, pb: cython.double,
             tau: cython.double) -> tuple[cython.double, cython.double]:
        """One classical RK4 step (as models.numerics.rk4_step)."""
        half: cython.double = 0.5 * tau
        k1a, k1b = self._rhs(s, pa, pb)
        k2a, k2b = self._rhs(s + half, pa + half * k1a, pb + half * k1b)
        k3a, k3b = self._rhs(s + half, pa + half * k2a, pb + half * k2b)
        k4a, k4b = self._rhs(s + tau, pa + tau * k3a, pb + tau * k3b)
        sixth: cython.double = tau / 6.0
        return (pa + sixth * (k1a + 2.0 * k2a + 2.0 * k3a + k4a), pb + sixth * (k1b + 2.0 * k2b + 2.0 * k3b + k4b))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _integrate(self, pa: cython.double, pb: cython.double, h: cython.double) -> cython.int:
        """Integrate over the step into ``p_A``, ``p_B``: 0, or -1 where the stiffness needs more
        substeps than allowed (``fault_h``, ``fault_rate``)."""
        s: cython.double = 0.0
        remaining: cython.double = h
        while True:
            rate: cython.double = self._rate(pa, pb)
            n: cython.int = substep_count(remaining, rate, _MAX_SUBSTEPS)
            if n < 0:
                self.fault_h, self.fault_rate = remaining, rate
                return -1
            if n == 1:
                self.p_A, self.p_B = self._rk4(s, pa, pb, remaining)
                return 0
            tau: cython.double = remaining / n
            pa, pb = self._rk4(s, pa, pb, tau)
            s += tau
            remaining = h - s

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _both(self, pa: cython.double, pb: cython.double, h: cython.double) -> cython.int:
        """Both ports from ``pa``, ``pb`` over the step (:meth:`_integrate`)."""
        self.both = True
        return self._integrate(pa, pb, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _one(self, gain: cython.double, p0: cython.double, source: cython.double, c0: cython.double,
             dc: cython.double, inv_z: cython.double, h: cython.double) -> cython.int:
        """One port alone from ``p0`` over the step, into ``p_A`` (:meth:`_integrate`)."""
        ga, sa, ca0, dca, iza = self.ga, self.sa, self.ca0, self.dca, self.iza
        self.ga, self.sa, self.ca0, self.dca, self.iza = gain, source, c0, dc, inv_z
        self.both = False
        code: cython.int = self._integrate(p0, 0.0, h)
        self.ga, self.sa, self.ca0, self.dca, self.iza = ga, sa, ca0, dca, iza
        return code
