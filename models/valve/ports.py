"""The pressures of a servovalve's ports A and B over one step (without the full metering).

With the spool set for the step (flow coefficient ``K``, port A open to the source ``s_A``, port
B to ``s_B``), a port with oil volume ``V`` (``gain = beta/V``) integrates

    dp/dt = gain * (K dp/(dp^2 + dp_t^2)^(1/4) + (c0 + dc s - p)/Zc),   dp = s_X - p,

the regularised orifice (:func:`models.numerics.orifice_flow`) and the flow from the connected
line with its wave interpolated over the step (:mod:`models.interface`). Both ports with a
volume are integrated together, a single one alone; RK4 substeps follow the stiffness
(:class:`models.numerics.Ode`). Compiled it runs without Python (:mod:`models._compiled`).
"""

from __future__ import annotations

import cython

if not cython.compiled:  # compiled: cimported (ports.pxd)
    from ..numerics import Ode, State, orifice_conductance, orifice_flow


@cython.cclass
class PortPressures(Ode):
    """The port equations of one step (module docstring), an :class:`~models.numerics.Ode`.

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
    def _rhs(self, s: cython.double, y: State) -> State:
        """The derivatives of the ports integrated, ``y = (p_A, p_B, -, -)``: both, or A alone
        (``both`` false: ``p_A`` is the port's, with A's waves and gain set to it)."""
        pa: cython.double = y[0]
        pb: cython.double = y[1]
        da: cython.double = self.ga * (orifice_flow(self.kv, self.sa - pa, self.dp_t) + (self.ca0 + self.dca * s - pa)
                                       * self.iza)
        db: cython.double = 0.0
        if self.both:
            db = self.gb * (orifice_flow(self.kv, self.sb - pb, self.dp_t) + (self.cb0 + self.dcb * s - pb) * self.izb)
        return (da, db, 0.0, 0.0)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rate(self, y: State) -> cython.double:
        """[1/s] the fastest rate: each port's gain times its orifice's and line's conductance."""
        ra: cython.double = self.ga * (orifice_conductance(self.kv, self.sa - y[0], self.dp_t) + self.iza)
        if not self.both:
            return ra
        rb: cython.double = self.gb * (orifice_conductance(self.kv, self.sb - y[1], self.dp_t) + self.izb)
        return rb if rb > ra else ra

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _integrate(self, pa: cython.double, pb: cython.double, h: cython.double) -> cython.int:
        """Integrate over the step into ``p_A``, ``p_B`` (:meth:`models.numerics.Ode._solve`): 0,
        or -1 where the stiffness needs more substeps than allowed (``fault_h``, ``fault_rate``)."""
        code: cython.int = self._solve((pa, pb, 0.0, 0.0), h)
        if code == 0:
            self.p_A, self.p_B = self.end[0], self.end[1]
        return code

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
