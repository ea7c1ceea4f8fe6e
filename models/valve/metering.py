"""The servovalve's metering near null (lap, leakage) and its supply and tank nodes P and T.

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

Nodes. Port A's (B's) pressure is a state with its port volume or algebraic without one, as for
the critical centre (:mod:`models.valve`); an algebraic port solves
``p = c + Zc (q_in(p) - q_out(p))`` (:func:`solve_port`). A connected P or T is a state with its
own port volume (``port_volume_P``, ``port_volume_T``):

    dp_P/dt = beta/V_P (q_P - Q_P),      dp_T/dt = beta/V_T (q_T + Q_T),      q_X = (c_X - p_X)/Zc_X,

``q_X`` the flow arriving from the connected line. A state rather than an algebraic node: P is
coupled to both A and B through the edges, so an algebraic P (and T) would make the boundary a
nonlinear system of up to four pressures to solve at every RK4 stage; with a volume each node
stays a scalar ODE (or a scalar monotone equation for an algebraic A or B), and the valve's
internal passages have a volume anyway.
"""

from __future__ import annotations

import math

from ..cavitation import lumped_cavity
from ..numerics import integrate, orifice_conductance, orifice_flow

NEWTON_TOLERANCE = 1e-12
"""Relative tolerance of an algebraic port pressure."""
A, B, P, T = range(4)
"""The nodes' places in a pressure vector ``[p_A, p_B, p_P, p_T]``."""


def solve_port(c: float, z: float, k_in: float, p_in: float, k_out: float, p_out: float, dp_t: float,
               guess: float) -> float:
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
    lo, hi = min(c, p_in, p_out), max(c, p_in, p_out)
    p = min(hi, max(lo, guess))
    scale = max(abs(lo), abs(hi), dp_t)
    for _ in range(100):
        q = orifice_flow(k_in, p_in - p, dp_t)
        if k_out:
            q -= orifice_flow(k_out, p - p_out, dp_t)
        residual = p - c - z * q
        if residual == 0.0:
            return p
        if residual < 0:
            lo = p
        else:
            hi = p
        dq = orifice_conductance(k_in, p_in - p, dp_t)
        if k_out:
            dq += orifice_conductance(k_out, p - p_out, dp_t)
        new = p - residual / (1.0 + z * dq)
        if not lo <= new <= hi:
            new = 0.5 * (lo + hi)
        if abs(new - p) <= NEWTON_TOLERANCE * scale:
            return new
        p = new
    return p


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
        k, u, x_l = self.coefficient, self.underlap, self.leakage
        return k * (max(0.0, u + x_v) + x_l), k * (max(0.0, u - x_v) + x_l)

    def flows(self, k1: float, k2: float, p: list[float]) -> tuple[float, float, float, float]:
        """The nodes' flows at the pressures ``p = [p_A, p_B, p_P, p_T]`` [Pa].

        Returns
        -------
        Q_A, Q_B, Q_P, Q_T : float
            [m^3/s] into A and B from the valve, drawn from P, returned to T (module docstring).
        """
        dp_t, pa, pb, pp, pt = self.dp_t, p[A], p[B], p[P], p[T]
        q_pa, q_at = orifice_flow(k1, pp - pa, dp_t), orifice_flow(k2, pa - pt, dp_t)
        q_pb, q_bt = orifice_flow(k2, pp - pb, dp_t), orifice_flow(k1, pb - pt, dp_t)
        return q_pa - q_at, q_pb - q_bt, q_pa + q_pb, q_at + q_bt

    def conductances(self, k1: float, k2: float, p: list[float]) -> tuple[float, float, float, float]:
        """Each node's summed edge conductance at the pressures ``p`` [m^3/(s*Pa)], for the stiffness."""
        dp_t, pa, pb, pp, pt = self.dp_t, p[A], p[B], p[P], p[T]
        g_pa, g_at = orifice_conductance(k1, pp - pa, dp_t), orifice_conductance(k2, pa - pt, dp_t)
        g_pb, g_bt = orifice_conductance(k2, pp - pb, dp_t), orifice_conductance(k1, pb - pt, dp_t)
        return g_pa + g_at, g_pb + g_bt, g_pa + g_pb, g_at + g_bt

    def port(self, node: int, c: float, z: float, k1: float, k2: float, p: list[float]) -> float:
        """The pressure [Pa] of the algebraic port ``node`` (A or B) seeing the wave ``c``, ``z``,
        the other pressures ``p`` held (:func:`solve_port`, from ``p[node]``)."""
        k_in, k_out = (k1, k2) if node == A else (k2, k1)
        return solve_port(c, z, k_in, p[P], k_out, p[T], self.dp_t, p[node])


class MeteredPorts:
    """The valve's node pressures over a step with the full metering (module docstring).

    Parameters
    ----------
    edges : Edges
        The metering edges.
    volumes : sequence of float or None
        [m^3] the port volumes of A, B, P, T: a state's; 0 for an algebraic A or B, ``None`` for
        an unconnected P or T (an ideal pressure, held at its value in the pressure vector).
    bulk_modulus : float
        [Pa] ``beta`` of the oil (the liquid's, with entrained air).
    air : callable or None, optional
        ``p -> beta_e(p)`` with entrained air (:func:`models.oil.air_law`); ``None``: ``beta``.
    floor : float or None, optional
        [Pa] gauge vapour pressure with cavitation on (:mod:`models.cavitation`): the state nodes
        integrate the liquid state ``s`` and read ``p = max(s, p_v)``; ``None``: no bound.

    Attributes
    ----------
    liquid : list of float
        [Pa] each node's liquid state ``s`` (its pressure while no cavity is open).
    """

    def __init__(self, edges: Edges, volumes, bulk_modulus: float, air=None, floor=None):
        self.edges, self.volumes = edges, tuple(volumes)
        self.gains = tuple(None if v is None else bulk_modulus / v if v > 0 else 0.0 for v in self.volumes)
        self.states = tuple(j for j, g in enumerate(self.gains) if g)
        self.algebraic = tuple(j for j in (A, B) if not self.gains[j])
        self.bulk_modulus, self.air, self.floor = bulk_modulus, air, floor
        self._cavity_stiffness = None if floor is None else bulk_modulus if air is None else air(floor)
        self.liquid = [0.0] * 4

    def start(self, x_v: float, p: list[float], c: list[float], z: list[float]) -> list[float]:
        """The pressures at the start: the algebraic ports solved with the waves ``c``, ``z``."""
        k1, k2 = self.edges.coefficients(x_v)
        p = list(p)
        for j in self.algebraic:
            p[j] = self.edges.port(j, c[j], z[j], k1, k2, p)
        self.liquid = list(p)
        return p

    def advance(self, x0: float, x1: float, p: list[float], ramps, c: list[float], z: list[float],
                h: float) -> list[float]:
        """The pressures ``[p_A, p_B, p_P, p_T]`` [Pa] at the end of a step of ``h`` [s].

        Parameters
        ----------
        x0, x1 : float
            [m] the spool position at the step's start and end, linear in between (equal: held).
            The step is split where an edge opens or closes (``x_v = +-u``), where the flows
            have a kink.
        p : list of float
            [Pa] the pressures at the step's start (an ideal P or T: its pressure).
        ramps : sequence
            Per node the wave over the step, ``(c0, dc, 1/Zc)`` of
            :meth:`models.waves.ArrivingWave.over_step`, or ``None`` for an ideal P or T.
        c, z : list of float
            Per node the new wave [Pa] and impedance [Pa*s/m^3] (used by the connected nodes).
        h : float
            [s] the step.
        """
        cur = list(p)
        if self.states:
            y = [self.liquid[j] for j in self.states]
            start, u = 0.0, self.edges.underlap
            kinks = sorted((k - x0) / (x1 - x0) * h for k in {u, -u} if min(x0, x1) < k < max(x0, x1))
            for end in kinks + [h]:
                y = self._segment(y, x0, (x1 - x0) / h, start, end - start, ramps, z, cur)
                start = end
            self._read(y, cur)
        k1, k2 = self.edges.coefficients(x1)
        for j in self.algebraic:  # with the new wave exactly, as p = c - Zc q requires at the step's end
            cur[j] = self.edges.port(j, c[j], z[j], k1, k2, cur)
        return cur

    def _read(self, y, cur: list[float]) -> None:
        """The states ``y`` into ``liquid`` and their pressures into ``cur``."""
        for j, v in zip(self.states, y):
            self.liquid[j] = v
        self._pressures(y, cur)

    def _pressures(self, y, cur: list[float]) -> None:
        """The pressures of the states ``y`` into ``cur``: ``s``, or ``max(s, p_v)`` with cavitation."""
        floor = self.floor
        for j, v in zip(self.states, y):
            cur[j] = v if floor is None else max(v, floor)

    def _segment(self, y, x0: float, dx: float, a: float, span: float, ramps, z, cur):
        """The states ``y`` over ``span`` from ``a`` in the step, the spool at ``x0 + dx s``."""
        edges, gains, states, algebraic, air = self.edges, self.gains, self.states, self.algebraic, self.air
        scale = None if air is None else 1.0 / self.bulk_modulus
        held = edges.coefficients(x0 + dx * a) if dx == 0.0 else None
        ends = edges.coefficients(x0 + dx * a), edges.coefficients(x0 + dx * (a + span))
        widest = held or (max(ends[0][0], ends[1][0]), max(ends[0][1], ends[1][1]))  # linear between the kinks

        def nodes(s, y):
            self._pressures(y, cur)
            k = held or edges.coefficients(x0 + dx * s)
            for j in algebraic:
                c0, dc, _ = ramps[j]
                cur[j] = edges.port(j, c0 + dc * s, z[j], k[0], k[1], cur)
            return k

        def rhs(s, y):
            s += a
            k1, k2 = nodes(s, y)
            q_a, q_b, q_p, q_t = edges.flows(k1, k2, cur)
            net = (q_a, q_b, -q_p, q_t)
            if scale is None:
                return [gains[j] * (net[j] + (ramps[j][0] + ramps[j][1] * s - cur[j]) * ramps[j][2]) for j in states]
            return [gains[j] * air(cur[j]) * scale * (net[j] + (ramps[j][0] + ramps[j][1] * s - cur[j]) * ramps[j][2])
                    for j in states]

        def rate(y):  # Gershgorin: the node's own conductances and its coupling to its neighbours
            self._pressures(y, cur)
            g = edges.conductances(widest[0], widest[1], cur)
            return max(gains[j] * (2.0 * g[j] + ramps[j][2]) for j in states)  # beta bounds beta_e (models.oil)

        return integrate(rhs, rate, y, span)

    def cavity(self, j: int) -> float:
        """[m^3] the vapour cavity at node ``j`` (a state; :func:`models.cavitation.lumped_cavity`)."""
        if self.floor is None or not self.gains[j]:
            return 0.0
        return lumped_cavity(self.volumes[j], self.liquid[j], self.floor, self._cavity_stiffness)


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
