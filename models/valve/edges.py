"""The servovalve's four metering edges: the lap, the null leakage, their flows, an algebraic port.

Edges (Merritt 1967, *Hydraulic Control Systems*, ch. 5, the four-way spool valve with matched
and symmetric orifices; an underlapped valve is his "open-center" valve). The spool's four
metering edges are sharp-edged orifices of the width ``w`` with the openings

    a_PA = a_BT = max(0, u + x_v) + x_l,        a_PB = a_AT = max(0, u - x_v) + x_l,

``u`` the signed lap (``underlap``: > 0 underlapped, every edge open by ``u`` at null; < 0
overlapped, a dead band ``|x_v| < -u`` in which no edge opens; 0 the critical centre) and ``x_l``
the leakage opening below. Each passes ``q_e = Cd w a_e sqrt(2 dp_e / rho)`` (regularised near
``dp = 0``, :func:`models.numerics.orifice_flow`), so the flows out of the valve's internals are

    Q_A = q_PA - q_AT,   Q_B = q_PB - q_BT      into ports A and B,
    Q_P = q_PA + q_PB                           drawn from P,
    Q_T = q_AT + q_BT                           returned to T.

Leakage. A real critical-centre spool leaks through its radial clearance. Here the leakage is a
constant opening ``x_l`` added to every edge, turbulent like the edges: Simscape Fluids' 4-way
directional valve adds a "leakage area" to each orifice's area, Hopsan's 4/3 valve takes a small
underlap (its default overlap is -1 um) for the same purpose. Why turbulent rather than laminar
(the viscous flow through the radial clearance, as Merritt treats a practical critical-centre
valve's leakage, ``Q ~ dp``): the valve has no viscosity parameter and a datasheet gives one flow
at one pressure, which either law meets; a turbulent leak adds to the underlap's opening, so the
null flow of a valve with both is exactly the sum of the two, and the null pressure gain keeps
the underlap's form below (a laminar leak would scale with ``dp``, not ``sqrt(dp)``, away from
the rated pressure, and give a pressure gain that depends on the viscosity). ``x_l``
is set from ``null_leakage`` ``Q_n``, the flow from P to T at null with A and B blocked, at the
valve's ``supply_pressure`` and ``tank_pressure``: by symmetry both blocked ports sit at
``(Ps + Pt)/2``, each of the two paths P->A->T and P->B->T drops ``(Ps - Pt)/2`` per edge, so

    Q_n = 2 Cd w x_l sqrt((Ps - Pt)/rho),

solved for ``x_l`` with the regularised orifice law (which is linear in the opening), so that
the valve meets ``Q_n`` at those pressures to round-off. With an underlap, the underlap's own
null flow, ``2 Cd w u sqrt((Ps - Pt)/rho)``, adds to ``Q_n``.

Null pressure gain. With A and B blocked (``Q_A = Q_B = 0``), ``Pt = 0`` and the openings
``a_1 = u0 + x_v``, ``a_2 = u0 - x_v`` (``u0 = u + x_l``), port A sits where
``a_1 sqrt(Ps - p_A) = a_2 sqrt(p_A)``: ``p_A = Ps a_1^2/(a_1^2 + a_2^2)``, ``p_B = Ps - p_A``,
so ``P_L = p_A - p_B = 2 Ps u0 x_v/(u0^2 + x_v^2)`` and ``dP_L/dx_v = 2 Ps/u0`` at null (derived
here for these edges; Merritt's open-centre analysis is the same model). Linearised at the operating point of
:mod:`models.linear` (:func:`port_coefficients`) the same edges give the flow gain and the
flow-pressure coefficient, ``K_q0 = 2 Cd w sqrt(Ps/rho)`` and ``K_c0 = Cd w u0 sqrt(Ps/rho)/Ps``
at null, whose ratio is that pressure gain.

The valve's nodes over a step with these edges are :mod:`models.valve.metering`'s.
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import fabs

if not cython.compiled:  # compiled: cimported (edges.pxd)
    from ..numerics import State, orifice_conductance, orifice_flow

NEWTON_TOLERANCE = 1e-12
"""Relative tolerance of an algebraic port pressure."""
_NEWTON_TOLERANCE = NEWTON_TOLERANCE  # a C double compiled (edges.pxd)
if not cython.compiled:  # compiled: edges.pxd's enum
    A, B, P, T = range(4)
# A, B, P, T: the nodes' places in a pressure vector ``(p_A, p_B, p_P, p_T)``.


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def solve_port(c: cython.double, z: cython.double, k_in: cython.double, p_in: cython.double, k_out: cython.double,
               p_out: cython.double, dp_t: cython.double, guess: cython.double) -> cython.double:
    """Solve ``p = c + z (orifice_flow(k_in, p_in - p) - orifice_flow(k_out, p - p_out))`` for ``p``.

    An algebraic valve port (no port volume): the edge from ``p_in`` fills it, the edge to
    ``p_out`` empties it, and the connected line takes the difference (``p = c - Zc q``).
    Safeguarded Newton: the residual ``p - c - z Q(p)`` is strictly increasing and changes sign
    between the least and the greatest of ``c``, ``p_in`` and ``p_out``, which bracket the root.
    With ``k_out = 0`` and ``p_out = p_in`` it is the critical centre's one-edge port.

    Parameters
    ----------
    c : float
        [Pa] the wave arriving at the port.
    z : float
        [Pa*s/m^3] the connected component's impedance ``Zc``.
    k_in, k_out : float
        [m^3/(s*Pa^0.5)] the flow coefficients of the filling and the emptying edge (>= 0).
    p_in, p_out : float
        [Pa] the pressures upstream of the filling edge and downstream of the emptying edge.
    dp_t : float
        [Pa] the orifices' transition pressure.
    guess : float
        [Pa] where Newton starts (clipped into the bracket).

    Returns
    -------
    float
        [Pa] the port pressure, to a relative :data:`NEWTON_TOLERANCE`.
    """
    if k_in == 0.0 and k_out == 0.0:
        return c
    lo: cython.double = _smaller(_smaller(c, p_in), p_out)
    hi: cython.double = _larger(_larger(c, p_in), p_out)
    p: cython.double = _smaller(hi, _larger(lo, guess))
    scale: cython.double = _larger(_larger(fabs(lo), fabs(hi)), dp_t)
    i: cython.int
    for i in range(100):
        q: cython.double = orifice_flow(k_in, p_in - p, dp_t)
        if k_out != 0.0:
            q -= orifice_flow(k_out, p - p_out, dp_t)
        residual: cython.double = p - c - z * q
        if residual == 0.0:
            return p
        if residual < 0:
            lo = p
        else:
            hi = p
        dq: cython.double = orifice_conductance(k_in, p_in - p, dp_t)
        if k_out != 0.0:
            dq += orifice_conductance(k_out, p - p_out, dp_t)
        new: cython.double = p - residual / (1.0 + z * dq)
        if not lo <= new <= hi:
            new = 0.5 * (lo + hi)
        if fabs(new - p) <= _NEWTON_TOLERANCE * scale:
            return new
        p = new
    return p


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _smaller(a: cython.double, b: cython.double) -> cython.double:
    """``min(a, b)`` as Python takes it (``a`` unless ``b`` is smaller)."""
    return b if b < a else a


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _larger(a: cython.double, b: cython.double) -> cython.double:
    """``max(a, b)`` as Python takes it (``a`` unless ``b`` is larger)."""
    return b if b > a else a


@cython.cclass
class Edges:
    """The four metering edges: their flow coefficients at a spool position, their flows.

    Parameters
    ----------
    coefficient : float
        [m^2/(s*Pa^0.5)] ``Cd w sqrt(2/rho)``, an edge's flow coefficient per metre of opening.
    underlap : float
        [m] the signed lap ``u`` (module docstring).
    leakage_opening : float
        [m] ``x_l``, added to every edge.
    transition_pressure : float
        [Pa] the orifices' regularisation (:func:`models.numerics.orifice_flow`).
    """

    def __init__(self, coefficient: float, underlap: float, leakage_opening: float, transition_pressure: float):
        self.coefficient, self.underlap, self.leakage = coefficient, underlap, leakage_opening
        self.dp_t = transition_pressure

    def coefficients(self, x_v: float) -> tuple[float, float]:
        """The edges' flow coefficients at the spool position ``x_v`` [m].

        Returns
        -------
        k1, k2 : float
            [m^3/(s*Pa^0.5)] of P->A and B->T (opening ``u + x_v``), of P->B and A->T (``u - x_v``).
        """
        return self._coefficients(x_v)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _coefficients(self, x_v: cython.double) -> tuple[cython.double, cython.double]:
        k: cython.double = self.coefficient
        u: cython.double = self.underlap
        x_l: cython.double = self.leakage
        return (k * (_larger(0.0, u + x_v) + x_l), k * (_larger(0.0, u - x_v) + x_l))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _flows(self, k1: cython.double, k2: cython.double, p: State) -> State:
        """The nodes' flows ``(Q_A, Q_B, Q_P, Q_T)`` [m^3/s] at the pressures ``p = (p_A, p_B, p_P, p_T)``
        [Pa]: into A and B from the valve, drawn from P, returned to T (module docstring)."""
        dp_t: cython.double = self.dp_t
        q_pa: cython.double = orifice_flow(k1, p[2] - p[0], dp_t)
        q_at: cython.double = orifice_flow(k2, p[0] - p[3], dp_t)
        q_pb: cython.double = orifice_flow(k2, p[2] - p[1], dp_t)
        q_bt: cython.double = orifice_flow(k1, p[1] - p[3], dp_t)
        return (q_pa - q_at, q_pb - q_bt, q_pa + q_pb, q_at + q_bt)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _conductances(self, k1: cython.double, k2: cython.double, p: State) -> State:
        """Each node's summed edge conductance at the pressures ``p`` [m^3/(s*Pa)], for the stiffness."""
        dp_t: cython.double = self.dp_t
        g_pa: cython.double = orifice_conductance(k1, p[2] - p[0], dp_t)
        g_at: cython.double = orifice_conductance(k2, p[0] - p[3], dp_t)
        g_pb: cython.double = orifice_conductance(k2, p[2] - p[1], dp_t)
        g_bt: cython.double = orifice_conductance(k1, p[1] - p[3], dp_t)
        return (g_pa + g_at, g_pb + g_bt, g_pa + g_pb, g_at + g_bt)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _port(self, node: cython.int, c: cython.double, z: cython.double, k1: cython.double, k2: cython.double,
              p: State) -> cython.double:
        """The pressure [Pa] of the algebraic port ``node`` (A or B) seeing the wave ``c``, ``z``,
        the other pressures ``p`` held (:func:`solve_port`, from ``p[node]``)."""
        if node == A:
            return solve_port(c, z, k1, p[2], k2, p[3], self.dp_t, p[0])
        return solve_port(c, z, k2, p[2], k1, p[3], self.dp_t, p[1])


def port_coefficients(edges: Edges, x_v0: float, supply: float, tank: float, load: float) -> tuple[float, float]:
    """Port A's linearised flow at the symmetric operating point of a double-rod cylinder.

    The port pressures there are ``p_A = Pt + (Ps - Pt + P_L)/2``, ``p_B = Ps + Pt - p_A``, so
    P->A drops ``d1 = (Ps - Pt - P_L)/2`` and A->T ``d2 = (Ps - Pt + P_L)/2``; with the
    square-root law (no regularisation, as :mod:`models.linear`)

        dQ_A/dx_v = Cd w sqrt(2/rho) ([u + x_v0 >= 0] sqrt(d1) + [u - x_v0 > 0] sqrt(d2)),
        -dQ_A/dp_A = Cd w sqrt(2/rho) (a_PA/(2 sqrt(d1)) + a_AT/(2 sqrt(d2))).

    (The opening edge counts at ``u + x_v0 = 0``, as the critical centre's flow gain at null.)

    Parameters
    ----------
    edges : Edges
        The metering edges.
    x_v0 : float
        [m] the spool position (>= 0; the valve is symmetric).
    supply, tank, load : float
        [Pa] ``Ps``, ``Pt`` and the load pressure ``P_L`` (``< Ps - Pt``).

    Returns
    -------
    flow_gain : float
        [m^2/s] ``dQ_A/dx_v``.
    conductance : float
        [m^3/(s*Pa)] ``-dQ_A/dp_A``, twice the load flow's ``K_c``.
    """
    k, u, x_l = edges.coefficient, edges.underlap, edges.leakage
    d1, d2 = (supply - tank - load) / 2, (supply - tank + load) / 2
    gain = k * ((math.sqrt(d1) if u + x_v0 >= 0 else 0.0) + (math.sqrt(d2) if u - x_v0 > 0 else 0.0))
    a1, a2 = max(0.0, u + x_v0) + x_l, max(0.0, u - x_v0) + x_l
    return gain, k * (a1 / (2 * math.sqrt(d1)) + a2 / (2 * math.sqrt(d2)))
