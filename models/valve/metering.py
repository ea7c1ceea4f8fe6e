"""The servovalve's full metering over a step: its nodes A, B and the supply and tank nodes P and T.

The edges between them (lap, null leakage) are :mod:`models.valve.edges`'s.

Nodes. Port A's (B's) pressure is a state with its port volume or algebraic without one, as for
the critical centre (:mod:`models.valve.servovalve`); an algebraic port solves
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

import cython

from .edges import Edges

if not cython.compiled:  # compiled: cimported (metering.pxd)
    from .edges import A, B, P, T
    from ..cavitation import lumped_cavity
    from ..numerics import Ode, State
    from ..oil import effective_bulk_modulus


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _set(v: State, j: cython.int, x: cython.double) -> State:
    """``v`` with its element ``j`` replaced by ``x``."""
    if j == 0:
        return (x, v[1], v[2], v[3])
    if j == 1:
        return (v[0], x, v[2], v[3])
    if j == 2:
        return (v[0], v[1], x, v[3])
    return (v[0], v[1], v[2], x)


@cython.cclass
class MeteredPorts(Ode):
    """The valve's node pressures over a step with the full metering (module docstring), an
    :class:`~models.numerics.Ode` of the nodes' liquid states ``(s_A, s_B, s_P, s_T)`` (a node that
    is not a state keeps its place, with derivative 0).

    Parameters
    ----------
    edges : Edges
        The metering edges.
    volumes : sequence of float or None
        [m^3] the port volumes of A, B, P, T: a state's; 0 for an algebraic A or B, ``None`` for
        an unconnected P or T (an ideal pressure, held at its value in the pressure vector).
    bulk_modulus : float
        [Pa] ``beta`` of the oil (the liquid's, with entrained air).
    air : EntrainedAir or None, optional
        ``p -> beta_e(p)`` with entrained air (:func:`models.oil.air_law`); ``None``: ``beta``.
    floor : float or None, optional
        [Pa] gauge vapour pressure with cavitation on (:mod:`models.cavitation`): the state nodes
        integrate the liquid state ``s`` and read ``p = max(s, p_v)``; ``None``: no bound.

    Attributes
    ----------
    liquid : tuple of float
        [Pa] each node's liquid state ``s`` (its pressure while no cavity is open).
    pressures : tuple of float
        [Pa] ``(p_A, p_B, p_P, p_T)`` at the end of the last :meth:`start` or :meth:`_advance`.
    """

    def __init__(self, edges: Edges, volumes, bulk_modulus: float, air=None, floor=None):
        self.edges, self.volumes = edges, tuple(volumes)
        self.gains = tuple(None if v is None else bulk_modulus / v if v > 0 else 0.0 for v in self.volumes)
        self.states = tuple(j for j, g in enumerate(self.gains) if g)
        self.algebraic = tuple(j for j in (A, B) if not self.gains[j])
        self.bulk_modulus, self.air, self.floor = bulk_modulus, air, floor
        g = [x or 0.0 for x in self.gains]
        self._gain = (g[0], g[1], g[2], g[3])
        self._volume = tuple(v or 0.0 for v in self.volumes)
        self.connected_P, self.connected_T = self.gains[P] is not None, self.gains[T] is not None
        self._alg_A, self._alg_B = A in self.algebraic, B in self.algebraic
        self._has_air, self._scale = air is not None, 1.0 / bulk_modulus
        if air is not None:
            self._beta_l, self._fraction, self._exponent, self._p_atm = (air.liquid, air.air_fraction, air.exponent,
                                                                         air.atmospheric)
        self._has_floor, self._floor = floor is not None, floor or 0.0
        self._cavity_stiffness = 0.0 if floor is None else bulk_modulus if air is None else air(floor)
        self.liquid = self.pressures = self._c0 = self._dc = self._iz = self._c = self._z = (0.0, 0.0, 0.0, 0.0)

    def start(self, x_v: float, p, c, z) -> list[float]:
        """The pressures at the start: the algebraic ports solved with the waves ``c``, ``z`` (of A
        and B) from the pressures ``p`` (``[p_A, p_B, p_P, p_T]``, an ideal P or T: its pressure)."""
        k1, k2 = self.edges.coefficients(x_v)
        cur: State = (p[0], p[1], p[2], p[3])
        for j in self.algebraic:
            cur = _set(cur, j, self.edges._port(j, c[j], z[j], k1, k2, cur))
        self.liquid = self.pressures = cur
        return list(cur)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _set_waves(self, c0: State, dc: State, iz: State, c: State, z: State) -> cython.void:
        """Per node the wave over the step, ``c0 + dc s`` with ``iz = 1/Zc``
        (:meth:`models.waves.ArrivingWave.over_step`; an ideal P or T's unused), the new wave
        ``c`` [Pa] and the impedance ``z`` [Pa*s/m^3]."""
        self._c0, self._dc, self._iz, self._c, self._z = c0, dc, iz, c, z

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, x0: cython.double, x1: cython.double, p: State, h: cython.double) -> cython.int:
        """The pressures at the end of a step of ``h`` [s] into :attr:`pressures`, from ``p`` at its
        start, the waves of :meth:`_set_waves`; 0, or -1 where too stiff (``fault_h``, ``fault_rate``).

        The spool moves linearly from ``x0`` to ``x1`` [m] (equal: held); the step is split where
        an edge opens or closes (``x_v = +-u``), where the flows have a kink.
        """
        self.pressures = p
        if self.states:
            y: State = self.liquid
            u: cython.double = self.edges.underlap
            lo: cython.double = x1 if x1 < x0 else x0
            hi: cython.double = x1 if x1 > x0 else x0
            kinks: cython.int = 0
            t1: cython.double = 0.0
            t2: cython.double = 0.0
            if lo < u < hi:
                t1, kinks = (u - x0) / (x1 - x0) * h, 1
            if u != 0.0 and lo < -u < hi:
                t2 = (-u - x0) / (x1 - x0) * h
                if kinks == 0:
                    t1 = t2
                elif t2 < t1:
                    t1, t2 = t2, t1
                kinks += 1
            dx: cython.double = (x1 - x0) / h
            start: cython.double = 0.0
            if kinks > 0:
                if self._segment(y, x0, dx, 0.0, t1) < 0:
                    return -1
                y, start = self.end, t1
            if kinks > 1:
                if self._segment(y, x0, dx, t1, t2 - t1) < 0:
                    return -1
                y, start = self.end, t2
            if self._segment(y, x0, dx, start, h - start) < 0:
                return -1
            self.liquid = self.end
            self._pressures(self.end)
        k1, k2 = self.edges._coefficients(x1)
        if self._alg_A:  # with the new wave exactly, as p = c - Zc q requires at the step's end
            self.pressures = _set(self.pressures, 0, self.edges._port(0, self._c[0], self._z[0], k1, k2, self.pressures))
        if self._alg_B:
            self.pressures = _set(self.pressures, 1, self.edges._port(1, self._c[1], self._z[1], k1, k2, self.pressures))
        return 0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _segment(self, y: State, x0: cython.double, dx: cython.double, a: cython.double,
                 span: cython.double) -> cython.int:
        """The states from ``y`` over ``span`` from ``a`` in the step, the spool at ``x0 + dx s``,
        into ``end`` (:meth:`models.numerics.Ode._solve`)."""
        self._x0, self._dx, self._a, self._held = x0, dx, a, dx == 0.0
        k1, k2 = self.edges._coefficients(x0 + dx * a)
        e1, e2 = self.edges._coefficients(x0 + dx * (a + span))
        self._k1, self._k2 = k1, k2
        if self._held:
            self._w1, self._w2 = k1, k2
        else:  # the widest opening: linear between the kinks
            self._w1, self._w2 = e1 if e1 > k1 else k1, e2 if e2 > k2 else k2
        return self._solve(y, span)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _pressure(self, gain: cython.double, s: cython.double, p: cython.double) -> cython.double:
        """A node's pressure: ``p`` where it is not a state, else ``s``, or ``max(s, p_v)`` with cavitation."""
        if gain == 0.0:
            return p
        if self._has_floor and self._floor > s:
            return self._floor
        return s

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _pressures(self, y: State) -> cython.void:
        """The states ``y``'s pressures into :attr:`pressures` (:meth:`_pressure`)."""
        g: State = self._gain
        p: State = self.pressures
        self.pressures = (self._pressure(g[0], y[0], p[0]), self._pressure(g[1], y[1], p[1]),
                          self._pressure(g[2], y[2], p[2]), self._pressure(g[3], y[3], p[3]))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _nodes(self, s: cython.double, y: State) -> tuple[cython.double, cython.double]:
        """The pressures at ``s`` in the step with the states ``y``, the algebraic ports solved
        with the wave then; the edges' coefficients there."""
        self._pressures(y)
        k1: cython.double = self._k1
        k2: cython.double = self._k2
        if not self._held:
            k1, k2 = self.edges._coefficients(self._x0 + self._dx * s)
        if self._alg_A:
            self.pressures = _set(self.pressures, 0, self.edges._port(0, self._c0[0] + self._dc[0] * s, self._z[0],
                                                                      k1, k2, self.pressures))
        if self._alg_B:
            self.pressures = _set(self.pressures, 1, self.edges._port(1, self._c0[1] + self._dc[1] * s, self._z[1],
                                                                      k1, k2, self.pressures))
        return (k1, k2)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _derivative(self, gain: cython.double, net: cython.double, c0: cython.double, dc: cython.double,
                    iz: cython.double, p: cython.double, s: cython.double) -> cython.double:
        """A node's ``ds/dt`` at ``s`` in the step: ``beta/V`` (``beta_e(p)/V`` with air) times the
        edges' ``net`` flow and the line's; 0 where the node is not a state."""
        if gain == 0.0:
            return 0.0
        inflow: cython.double = net + (c0 + dc * s - p) * iz
        if not self._has_air:
            return gain * inflow
        return gain * effective_bulk_modulus(p, self._beta_l, self._fraction, self._exponent, self._p_atm) \
            * self._scale * inflow

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rhs(self, s: cython.double, y: State) -> State:
        s += self._a
        k1, k2 = self._nodes(s, y)
        p: State = self.pressures
        q: State = self.edges._flows(k1, k2, p)
        g: State = self._gain
        return (self._derivative(g[0], q[0], self._c0[0], self._dc[0], self._iz[0], p[0], s),
                self._derivative(g[1], q[1], self._c0[1], self._dc[1], self._iz[1], p[1], s),
                self._derivative(g[2], -q[2], self._c0[2], self._dc[2], self._iz[2], p[2], s),
                self._derivative(g[3], q[3], self._c0[3], self._dc[3], self._iz[3], p[3], s))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rate(self, y: State) -> cython.double:
        """Gershgorin: each state node's own conductances and its coupling to its neighbours, at
        the widest opening of the segment (``beta`` bounds ``beta_e``, :mod:`models.oil`)."""
        self._pressures(y)
        c: State = self.edges._conductances(self._w1, self._w2, self.pressures)
        g: State = self._gain
        iz: State = self._iz
        rate: cython.double = 0.0
        first: cython.bint = True  # the largest as Python's max takes it: the first, unless a later one is larger
        if g[0] != 0.0:
            rate, first = g[0] * (2.0 * c[0] + iz[0]), False
        if g[1] != 0.0 and (first or g[1] * (2.0 * c[1] + iz[1]) > rate):
            rate, first = g[1] * (2.0 * c[1] + iz[1]), False
        if g[2] != 0.0 and (first or g[2] * (2.0 * c[2] + iz[2]) > rate):
            rate, first = g[2] * (2.0 * c[2] + iz[2]), False
        if g[3] != 0.0 and (first or g[3] * (2.0 * c[3] + iz[3]) > rate):
            rate = g[3] * (2.0 * c[3] + iz[3])
        return rate

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _cavity(self, node: cython.int) -> cython.double:
        """[m^3] the vapour cavity at the node ``node`` (A or B: :func:`models.cavitation.lumped_cavity`)."""
        gain: cython.double = self._gain[0] if node == A else self._gain[1]
        if not self._has_floor or gain == 0.0:
            return 0.0
        if node == A:
            return lumped_cavity(self._volume[0], self.liquid[0], self._floor, self._cavity_stiffness)
        return lumped_cavity(self._volume[1], self.liquid[1], self._floor, self._cavity_stiffness)

    def cavity(self, j: int) -> float:
        """[m^3] the vapour cavity at port ``j`` (A or B; :meth:`_cavity`)."""
        return self._cavity(j)
