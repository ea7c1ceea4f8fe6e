"""The cylinder's equations over one step: the piston and its chambers, with the mode changes.

:class:`PistonDynamics` holds what :class:`~models.cylinder.Cylinder` needs to integrate one
communication step (the equations of :mod:`models.cylinder.model`'s docstring): the state ``y = (x, v,
s_A, s_B)`` (with cavitation the chambers' liquid states ``s``, whose pressures are ``max(s,
p_v)``), the waves of the step interpolated linearly, the friction law, the stops. It integrates
by RK4 substeps that follow the stiffness (:class:`models.numerics.Ode`'s RK4) and restarts at
each mode change (break-away, velocity reversal, arrival at a stop), located by regula falsi on
the substep length (:func:`models.numerics.crossing`); it is its own event function (an ``Ode``
is a :class:`~models.numerics.Crossing`). Compiled it runs without Python (:mod:`models._compiled`).
"""

from __future__ import annotations

import cython
from cython.cimports.libc.math import copysign, fabs, isfinite, sqrt

from ..numerics import MAX_SUBSTEPS

if not cython.compiled:  # compiled: cimported (piston.pxd)
    from ..numerics import Ode, State, crossing, substep_count
    from ..oil import effective_bulk_modulus

EVENT_TOLERANCE = 1e-9
"""Events are located to this fraction of the substep."""
MAX_EVENTS_PER_STEP = 64
"""More mode changes than this within one step means the piston chatters at the friction limit;
the last mode is then kept to the end of the step."""
_TOLERANCE, _MAX_EVENTS, _MAX_SUBSTEPS = EVENT_TOLERANCE, MAX_EVENTS_PER_STEP, MAX_SUBSTEPS  # C (piston.pxd)

# The event functions _g takes by `kind`: the break-away margin, the velocity (times the
# direction) and the distance to the stop ahead.
if not cython.compiled:  # compiled: piston.pxd (the state, (x, v, s_A, s_B), is numerics' State)
    BREAKAWAY, VELOCITY, STOP = 0, 1, 2


@cython.cclass
class PistonDynamics(Ode):
    """The piston's equations and their integration over a step (module docstring), an
    :class:`~models.numerics.Ode` of the state ``(x, v, s_A, s_B)`` that locates its own events.

    Parameters
    ----------
    params : CylinderParameters
        The cylinder's checked parameters.
    friction : PistonFriction
        Its friction law (:mod:`models.cylinder.friction`).
    air : EntrainedAir or None
        Its oil's bulk modulus law with entrained air, or ``None`` (the constant ``bulk_modulus``).
    floor : float or None
        [Pa] the chambers' vapour pressure (gauge) with cavitation on, else ``None``.

    Attributes
    ----------
    y0, y1, y2, y3 : float
        The state at the end of :meth:`_integrate` (``x`` [m], ``v`` [m/s], ``s_A``, ``s_B`` [Pa]).
    stuck : bool
        Whether the piston is at rest then; ``direction`` its sliding direction ``+-1``.
    fault_h, fault_rate : float
        [s], [1/s] where :meth:`_integrate` failed: the rest of the step and the rate that needs
        more substeps than allowed (:func:`models.numerics.substeps` says it).
    """

    def __init__(self, params, friction, air, floor):
        self.ap, self.m, self.beta = params.area, params.mass, params.bulk_modulus
        self.inv_m = 1.0 / self.m
        self.ci, self.ce = params.internal_leakage, params.external_leakage
        self.va0, self.vb0 = params.chamber_volume_A, params.chamber_volume_B
        self.x_max = params.stroke / 2
        self.x_min = -self.x_max
        self.friction = friction
        self.fs, self.b = friction.breakaway_force, friction.damping
        self.has_air = air is not None
        if air is not None:
            self.liquid, self.air_fraction = air.liquid, air.air_fraction
            self.exponent, self.atmospheric = air.exponent, air.atmospheric
        self.has_floor = floor is not None
        self.floor = floor if floor is not None else 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _waves(self, ca0: cython.double, dca: cython.double, inv_za: cython.double, cb0: cython.double,
               dcb: cython.double, inv_zb: cython.double, force: cython.double) -> cython.void:
        """Hold the step's waves ``c0 + dc s`` and ``1/Zc`` of each port, and the external force."""
        self.ca0, self.dca, self.inv_za = ca0, dca, inv_za
        self.cb0, self.dcb, self.inv_zb = cb0, dcb, inv_zb
        self.force = force

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _pressure(self, s: cython.double) -> cython.double:
        """A chamber's pressure from its liquid state: ``max(s, p_v)`` with cavitation, else ``s``."""
        if self.has_floor and self.floor > s:
            return self.floor
        return s

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _modulus(self, p: cython.double) -> cython.double:
        """[Pa] the oil's bulk modulus at the gauge pressure ``p`` (models.oil)."""
        if self.has_air:
            return effective_bulk_modulus(p, self.liquid, self.air_fraction, self.exponent, self.atmospheric)
        return self.beta

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rhs(self, s: cython.double, y: State) -> State:
        """The state's derivative at ``s`` within the step, sliding (``moving``, in ``d``) or stuck."""
        x: cython.double = y[0]
        v: cython.double = y[1]
        pa: cython.double = self._pressure(y[2])
        pb: cython.double = self._pressure(y[3])
        ap: cython.double = self.ap
        leak: cython.double = self.ci * (pa - pb)
        dpa: cython.double = self._modulus(pa) / (self.va0 + ap * x) * (
            (self.ca0 + self.dca * s - pa) * self.inv_za - ap * v - leak - self.ce * pa)
        dpb: cython.double = self._modulus(pb) / (self.vb0 - ap * x) * (
            (self.cb0 + self.dcb * s - pb) * self.inv_zb + ap * v + leak - self.ce * pb)
        acc: cython.double = 0.0
        if self.moving:
            acc = self.friction._net(self.d, ap * (pa - pb) + self.force, v) * self.inv_m
        return (v, acc, dpa, dpb)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _drive(self, y: State) -> cython.double:
        """[N] the driving force ``A_p (p_A - p_B) + F_ext``."""
        return self.ap * (self._pressure(y[2]) - self._pressure(y[3])) + self.force

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _margin(self, y: State) -> cython.double:
        """How far the driving force exceeds break-away (> 0: the piston moves); at a stop only
        a force away from it counts."""
        drive: cython.double = self._drive(y)
        if y[0] >= self.x_max:
            return -drive - self.fs
        if y[0] <= self.x_min:
            return drive - self.fs
        return fabs(drive) - self.fs

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rate(self, y: State) -> cython.double:
        """[1/s] the fastest rate of the equations at ``y`` (beta bounds the modulus with air too)."""
        ap: cython.double = self.ap
        va: cython.double = self.va0 + ap * y[0]
        vb: cython.double = self.vb0 - ap * y[0]
        smaller: cython.double = vb if vb < va else va
        inv_z: cython.double = self.inv_zb if self.inv_zb > self.inv_za else self.inv_za
        hydraulic: cython.double = self.beta / smaller * (inv_z + 2 * self.ci + self.ce)
        mechanical: cython.double = sqrt(self.beta * ap * ap * (1 / va + 1 / vb) / self.m) + self.b / self.m
        return mechanical if mechanical > hydraulic else hydraulic

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1.0, check=True)
    def _g(self, s: cython.double) -> cython.double:
        """The event function ``kind`` at ``s`` into the substep from ``(s0, e)``."""
        at: State = self._rk4(self.s0, self.e, s)
        if self.kind == BREAKAWAY:
            return self._margin(at)
        if self.kind == VELOCITY:
            return self.d * at[1]
        return self.d * (self.limit - at[0])

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1.0, check=True)
    def _locate(self, kind: cython.int, tau: cython.double, g0: cython.double, g1: cython.double) -> cython.double:
        """Where event ``kind`` happens within the substep of length ``tau`` from ``(s0, e)``."""
        self.kind = kind
        return crossing(self, 0.0, tau, g0, g1, _TOLERANCE * tau)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1, check=True)
    def _event(self, s0: cython.double, y: State, y1: State, tau: cython.double) -> cython.int:
        """Whether the mode changes within the substep ``y -> y1`` from ``s0`` of length ``tau``
        (1) or holds throughout (0); after a change, ``event_s``, ``event_y`` and ``stuck`` are
        the change's time into the substep, the state then and the new mode."""
        self.s0, self.e = s0, y
        if self.stuck:
            g1: cython.double = self._margin(y1)
            if g1 <= 0.0:
                return 0
            self.event_s = self._locate(BREAKAWAY, tau, self._margin(y), g1)
            self.event_y = self._rk4(s0, y, self.event_s)
            self.stuck = False  # break-away: slides from the next substep on
            return 1
        self.limit = self.x_max if self.d > 0 else self.x_min
        d: cython.double = self.d
        found: cython.bint = False
        at_stop: cython.bint = False
        s: cython.double = 0.0
        if d * y1[1] <= 0.0:  # velocity reaches zero
            s = self._locate(VELOCITY, tau, d * y[1], d * y1[1])
            found = True
        if d * (self.limit - y1[0]) <= 0.0:  # end stop reached
            s_stop: cython.double = self._locate(STOP, tau, d * (self.limit - y[0]), d * (self.limit - y1[0]))
            if not found or s_stop < s:  # the earlier; at a tie the velocity's
                s, at_stop = s_stop, True
            found = True
        if not found:
            return 0
        state: State = self._rk4(s0, y, s)
        self.event_s = s
        self.event_y = (self.limit if at_stop else state[0], 0.0, state[2], state[3])
        self.stuck = True
        return 1

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1, check=True)
    def _integrate(self, y: State, stuck: cython.bint, d: cython.double, h: cython.double) -> cython.int:
        """The state at the end of the step into ``y0..y3``, ``stuck``, ``d``: RK4 substeps from
        ``y``, restarted at each mode change (:meth:`_event`), at most :data:`MAX_EVENTS_PER_STEP`
        of them. 0, or -1 where the stiffness needs too many substeps (``fault_h``, ``fault_rate``)."""
        self.stuck, self.d = stuck, d
        elapsed: cython.double = 0.0
        remaining: cython.double = h
        events: cython.int = 0
        while remaining > 0.0:
            if self.stuck and events < _MAX_EVENTS and self._margin(y) > 0.0:
                self.stuck, self.d = False, copysign(1.0, self._drive(y))
            self.moving = not self.stuck
            rate: cython.double = self._rate(y)
            n: cython.int = substep_count(remaining, rate, _MAX_SUBSTEPS)
            if n < 0:
                self.fault_h, self.fault_rate = remaining, rate
                return -1
            tau: cython.double = remaining if n == 1 else remaining / n
            y1: State = self._rk4(elapsed, y, tau)
            if events < _MAX_EVENTS and self._event(elapsed, y, y1, tau):
                y = self.event_y
                if not self.stuck:  # break-away: in the direction of the driving force
                    self.d = copysign(1.0, self._drive(y))
                elapsed += self.event_s
                remaining = h - elapsed
                events += 1
                continue
            y = y1
            elapsed += tau
            remaining = h - elapsed if n > 1 else 0.0
        self.y0, self.y1, self.y2, self.y3 = y
        return 0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _finite(self) -> cython.bint:
        return isfinite(self.y0) and isfinite(self.y1) and isfinite(self.y2) and isfinite(self.y3)
