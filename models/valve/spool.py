"""The servovalve's spool: from the valve current to the spool position ``x_v``.

The valve (:mod:`models.valve.servovalve`) holds one spool object, chosen once from its parameters by
:func:`valve_spool`, and asks it at every step where the spool is at the step's start and end
(:meth:`Spool.advance`); the current is held over the step. From current to position:

1. **Null bias** ``i_0`` (``null_bias``): ``u = i - i_0``, so the spool is centred at ``i = i_0``
   (the thesis's rig needed 2.4-2.6 mA to hold its piston, Chapter V).
2. **Hysteresis**: a play (backlash) operator of width ``w`` (``hysteresis``) between ``u`` and
   the current that moves the spool, ``u_p``,

       u_p <- min(u + w/2, max(u - w/2, u_p)),

   the simplest rate-independent hysteresis (Krasnosel'skii and Pokrovskii, *Systems with
   Hysteresis*, 1989, the "play"; Visintin, *Differential Models of Hysteresis*, 1994). Through
   a slow triangle of current the spool traces a loop whose width along the current axis is
   ``w`` everywhere: ``x_v = K_i (i - i_0 - w/2)`` rising, ``K_i (i - i_0 + w/2)`` falling.
   ``w`` is the full width of the loop, as a servovalve's data sheet quotes its hysteresis
   (e.g. "< 3 % of rated current"). ``u_p`` starts at 0, the middle of the band.
3. **Saturation**: the command ``c = K_i clip(u_p, -i_r, i_r)`` [m], as the thesis's static valve
   (``spool_gain`` ``K_i``, ``rated_current`` ``i_r``).
4. **Dynamics** from ``c`` to ``x_v``, of unit steady gain (``spool_dynamics``):

   - ``static``: ``x_v = c`` (the thesis: the spool follows the current at once);
   - ``first_order``: ``tau x' + x = c``, ``S(s) = 1/(tau s + 1)``;
   - ``second_order``: ``x'' + 2 zeta w_n x' + w_n^2 x = w_n^2 c``,
     ``S(s) = w_n^2/(s^2 + 2 zeta w_n s + w_n^2)``,

   the simplified transfer functions servovalve makers give for current to spool position (or
   flow): Thayer, *Transfer Functions for Moog Servovalves*, Moog Technical Bulletin 103, 1958,
   rev. 1965 (first or second order, meaningful over the frequency range the loop needs); Merritt,
   *Hydraulic Control Systems*, 1967 (the chapter on electrohydraulic servovalves).
5. **Stroke limit** ``|x_v| <= x_max`` (``spool_stroke``; 0 means ``K_i i_r``, where the rated
   current puts the spool): a hard, inelastic stop. A spool that reaches it stops there (its
   velocity is zeroed) and stays while the command pushes into it. The command never exceeds
   ``K_i i_r <= x_max`` (the parameters are checked so) and a first-order spool moves towards
   its command without overshoot, so only a second-order spool's overshoot meets the stop.

**Integration.** The current is held over the valve's step ``h``, so the command ``c`` is
constant and the linear spool is integrated exactly (zero-order-hold discretisation): first
order ``x(h) = c + (x(0) - c) exp(-h/tau)``; second order ``[x - c, x'](h) = exp(A h) [x - c,
x'](0)``, ``A = [[0, 1], [-w_n^2, -2 zeta w_n]]``, with ``exp(A h)`` in closed form (under-,
critically and over-damped alike). The stop is an event: the first time ``x`` reaches ``+-x_max``
within the step is located (:func:`models.numerics.crossing` on the exact solution,
bracketed on subintervals of at most 0.5 rad of ``w_n`` with each extremum checked, so that no
excursion past the stop is missed); from there the spool rests at the stop, or leaves it from
rest with the rest of the step integrated exactly again.

**Within the step** the valve takes ``x_v`` linear between the spool's exact positions at the
step's start and end. Its deviation from that chord is at most ``h^2/8 max|x''|``, and ``|x''|``
is at most about ``w_n^2`` (``1/tau^2``) times the distance to the command: for a 100 Hz spool at
the 57 us step of the 10-inch line, ``(w_n h)^2/8 = 1.6e-4`` of it.

At the start the spool is centred and at rest (a static spool is where the current puts it).
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import ceil, copysign, cos, cosh, exp, fabs, sin, sinh, sqrt

if not cython.compiled:  # compiled: cimported (spool.pxd), which also declares Matrix, exp(A s) as a C tuple
    from ..numerics import Crossing, crossing
    Matrix = tuple

SPOOL_DYNAMICS = ("static", "first_order", "second_order")
"""The values of the valve's ``spool_dynamics``."""

EVENT_TOLERANCE = 1e-12
"""Bracket of a stop event, as a fraction of the step."""

SUBINTERVAL_ANGLE = 0.5
"""[rad] The widest ``w_n`` times subinterval over which the stop is looked for between two
samples of the exact solution (a damped oscillation's velocity changes sign at most once there)."""

_TOLERANCE, _ANGLE = EVENT_TOLERANCE, SUBINTERVAL_ANGLE  # C doubles compiled (spool.pxd)
_NO_CONTACT = -1.0
"""What :meth:`SecondOrderSpool._first_contact` returns where the spool reaches no stop."""


@cython.cclass
class Spool(Crossing):
    """Current to spool position, the common part: null bias, play and saturation (module docstring).
    A :class:`~models.numerics.Crossing`, so that a spool locates the events of its own motion.

    Parameters
    ----------
    gain : float
        [m/A] ``K_i``.
    rated_current : float
        [A] ``i_r``, where the command saturates.
    null_bias : float
        [A] ``i_0``, the current that centres the spool.
    hysteresis : float
        [A] ``w``, the play's full width.
    stroke : float
        [m] ``x_max``, the stop.

    Attributes
    ----------
    x : float
        [m] the spool position at the end of the last step.
    played : float
        [A] the play's output ``u_p``.
    moving : bool
        Whether the position changes within a step (``False``: it is set at the step's start).
    thesis : bool
        Whether it is the thesis's spool, ``x_v = K_i clip(i)`` (static, no bias, no hysteresis),
        for which the valve keeps its original arithmetic.
    """

    def __init__(self, gain: float, rated_current: float, null_bias: float, hysteresis: float, stroke: float):
        self.gain, self.rated_current, self.null_bias = gain, rated_current, null_bias
        self.half_play, self.stroke = 0.5 * hysteresis, stroke
        self.thesis, self.moving = null_bias == 0.0 and hysteresis == 0.0, False
        self.played = self.x = 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _command(self, current: cython.double) -> cython.double:
        """The command ``c = K_i clip(play(i - i_0))`` [m] for the current [A]; it moves the play."""
        u: cython.double = current - self.null_bias
        w: cython.double = self.half_play
        played: cython.double = self.played if self.played > u - w else u - w  # min(u + w, max(u - w, u_p))
        if not played < u + w:
            played = u + w
        self.played = played
        i_r: cython.double = self.rated_current
        clipped: cython.double = played if played < i_r else i_r  # max(-i_r, min(i_r, u_p))
        return self.gain * (clipped if clipped > -i_r else -i_r)

    def start(self, current: float) -> float:
        """The position [m] at the start: a static spool where ``current`` puts it."""
        self.x = self._command(current)
        return self.x

    def advance(self, current: float, h: float) -> tuple[float, float]:
        """Move the spool over a step with ``current`` [A] held for ``h`` [s]: its positions [m] at
        the step's start and end (equal for a static spool, which takes the current's at once)."""
        return self._advance(current, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, current: cython.double, h: cython.double) -> tuple[cython.double, cython.double]:
        """:meth:`advance` (a static spool)."""
        self.x = self._command(current)
        return (self.x, self.x)


@cython.cclass
class FirstOrderSpool(Spool):
    """``tau x' + x = c``, integrated exactly over the step (module docstring).

    Parameters
    ----------
    time_constant : float
        [s] ``tau``.
    **common
        As :class:`Spool`.
    """

    def __init__(self, time_constant: float, **common):
        super().__init__(**common)
        self.thesis, self.moving = False, True
        self.time_constant = time_constant
        self._h = self._decay = math.nan

    def start(self, current: float) -> float:
        """Centred and at rest; the play takes the current."""
        self._command(current)
        self.x = 0.0
        return 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, current: cython.double, h: cython.double) -> tuple[cython.double, cython.double]:
        """``x(h) = c + (x(0) - c) exp(-h/tau)`` (see :meth:`Spool.advance`). It stays between
        its start and ``c``, within the stroke."""
        c: cython.double = self._command(current)
        if h != self._h:
            self._h, self._decay = h, exp(-h / self.time_constant)
        x0: cython.double = self.x
        self.x = c + (x0 - c) * self._decay
        return (x0, self.x)


@cython.cclass
class SecondOrderSpool(Spool):
    """``x'' + 2 zeta w_n x' + w_n^2 x = w_n^2 c``, exact over the step, with the stop as an event.

    Parameters
    ----------
    natural_frequency : float
        [rad/s] ``w_n``.
    damping : float
        [1] ``zeta``.
    **common
        As :class:`Spool`.

    Attributes
    ----------
    v : float
        [m/s] the spool velocity at the end of the last step.
    """

    def __init__(self, natural_frequency: float, damping: float, **common):
        super().__init__(**common)
        self.thesis, self.moving = False, True
        self.wn, self.zeta = natural_frequency, damping
        self.v = 0.0
        self._h, self._phi = math.nan, (1.0, 0.0, 0.0, 1.0)
        self._ex = self._ev = self._ec = 0.0  # the free motion _g follows, from (x, v) under c,
        self._side, self._velocity = 1.0, False  # and which of its event functions

    def start(self, current: float) -> float:
        """Centred and at rest; the play takes the current."""
        self._command(current)
        self.x = self.v = 0.0
        return 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _propagator(self, s: cython.double) -> Matrix:
        """``exp(A s)`` as ``(m11, m12, m21, m22)`` for the state ``[x - c, x']`` (module docstring).

        With ``a = -zeta w_n`` and ``d^2 = a^2 - w_n^2``: ``exp(A s) = exp(a s) (C I + S (A - a I))``,
        ``C = cosh(d s)``, ``S = sinh(d s)/d`` (``cos``, ``sin`` for an imaginary ``d``; their
        series near ``d = 0``, the critically damped case).
        """
        wn: cython.double = self.wn
        zeta: cython.double = self.zeta
        a: cython.double = -zeta * wn
        q: cython.double = (zeta * zeta - 1.0) * (wn * s) ** 2  # (d s)^2, negative when under-damped
        c: cython.double
        sn: cython.double
        r: cython.double
        if fabs(q) < 1e-6:
            c, sn = 1.0 + q / 2 + q * q / 24, s * (1.0 + q / 6 + q * q / 120)
        elif q < 0:
            r = sqrt(-q)
            c, sn = cos(r), s * sin(r) / r
        else:
            r = sqrt(q)
            c, sn = cosh(r), s * sinh(r) / r
        e: cython.double = exp(a * s)
        return (e * (c - a * sn), e * sn, -e * wn * wn * sn, e * (c + a * sn))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _free(self, x: cython.double, v: cython.double, c: cython.double,
              s: cython.double) -> tuple[cython.double, cython.double]:
        """The state ``s`` [s] after ``(x, v)`` with the command ``c`` held (no stop)."""
        m: Matrix = self._phi if s == self._h else self._propagator(s)
        e: cython.double = x - c
        return (c + m[0] * e + m[1] * v, m[2] * e + m[3] * v)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, current: cython.double, h: cython.double) -> tuple[cython.double, cython.double]:
        """Exact over the step, meeting the stop as an event (see :meth:`Spool.advance`)."""
        c: cython.double = self._command(current)
        if h != self._h:
            self._h, self._phi = h, self._propagator(h)
        x0: cython.double = self.x
        v0: cython.double = self.v
        x, v = self._free(x0, v0, c, h)
        if fabs(x) >= self.stroke or fabs(x0) >= self.stroke:  # at or past a stop (an excursion
            x, v = self._with_stop(x0, v0, c, h)               # within the step: see _past_stop)
        elif self.wn * h > _ANGLE or (v0 > 0) != (v > 0):
            x, v = self._with_stop(x0, v0, c, h)
        self.x, self.v = x, v
        return (x0, x)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _with_stop(self, x: cython.double, v: cython.double, c: cython.double,
                   h: cython.double) -> tuple[cython.double, cython.double]:
        """The step from ``(x, v)`` with the stop: rest at it while ``c`` pushes into it, else move
        freely to the first contact, stop there, and go on from rest."""
        limit: cython.double = self.stroke
        left: cython.double = h
        side: cython.double
        i: cython.int
        for i in range(8):  # a contact ends in rest at the stop or in a departure from rest; few per step
            if fabs(x) >= limit and v * x >= 0:  # at the stop, not moving away from it
                side = copysign(1.0, x)
                if c * side >= limit:            # the command pushes into the stop: it stays
                    return (side * limit, 0.0)
                x, v = side * limit, 0.0         # it leaves the stop from rest
            s: cython.double = self._first_contact(x, v, c, left)
            if s == _NO_CONTACT:
                return self._free(x, v, c, left)
            x, v, left = self._side * limit, 0.0, left - s
            if left <= 0.0:
                return (x, v)
        return (x, v)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _first_contact(self, x: cython.double, v: cython.double, c: cython.double,
                       span: cython.double) -> cython.double:
        """The first time in ``(0, span]`` at which the free motion from ``(x, v)`` reaches a stop,
        its side (``+-1.0``) in ``_side``; :data:`_NO_CONTACT` if it does not."""
        limit: cython.double = self.stroke
        n: cython.int = cython.cast(cython.int, ceil(self.wn * span / _ANGLE))
        if n < 1:
            n = 1
        tol: cython.double = _TOLERANCE * span
        s0: cython.double = 0.0
        x0: cython.double = x
        v0: cython.double = v
        self._ex, self._ev, self._ec = x, v, c
        k: cython.int
        for k in range(1, n + 1):
            s1: cython.double = span * k / n
            x1, v1 = self._free(x, v, c, s1)
            if (v0 > 0) != (v1 > 0) and v0 != 0:  # an extremum inside: a stop may lie before it
                self._velocity, self._side = True, copysign(1.0, v0)
                s_ext: cython.double = crossing(self, s0, s1, fabs(v0), -fabs(v1), tol)
                x_ext: cython.double = self._free(x, v, c, s_ext)[0]
                if fabs(x_ext) >= limit:
                    s1, x1 = s_ext, x_ext
            if fabs(x1) >= limit:
                self._velocity, self._side = False, copysign(1.0, x1)
                return crossing(self, s0, s1, self._side * x0 - limit, self._side * x1 - limit, tol)
            s0, x0, v0 = s1, x1, v1
        return _NO_CONTACT

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1.0, check=True)
    def _g(self, s: cython.double) -> cython.double:
        """The event function of :meth:`_first_contact` at ``s``: the free motion's velocity times
        ``_side`` (an extremum), or ``_side`` times its position less the stroke (a contact)."""
        x, v = self._free(self._ex, self._ev, self._ec, s)
        if self._velocity:
            return v * self._side
        return self._side * x - self.stroke


def valve_spool(params) -> Spool:
    """The spool of a valve with ``params`` (:class:`~models.valve.ServovalveParameters`,
    checked): its ``spool_dynamics`` chooses the class.

    Parameters
    ----------
    params : ServovalveParameters
        ``spool_gain``, ``rated_current``, ``null_bias``, ``hysteresis``, ``spool_stroke`` (0:
        ``spool_gain * rated_current``), and the chosen dynamics' ``spool_time_constant`` or
        ``spool_natural_frequency`` [Hz] and ``spool_damping``.

    Returns
    -------
    Spool
        A new spool, centred.
    """
    common = dict(gain=params.spool_gain, rated_current=params.rated_current, null_bias=params.null_bias,
                  hysteresis=params.hysteresis, stroke=params.spool_stroke or params.spool_gain * params.rated_current)
    if params.spool_dynamics == "first_order":
        return FirstOrderSpool(params.spool_time_constant, **common)
    if params.spool_dynamics == "second_order":
        return SecondOrderSpool(2 * math.pi * params.spool_natural_frequency, params.spool_damping, **common)
    return Spool(**common)


def spool_transfer(params) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
    """The spool's transfer function ``S(s) = x_v(s)/c(s)`` of unit steady gain, for the linear models.

    Parameters
    ----------
    params : ServovalveParameters
        The valve.

    Returns
    -------
    (numerator, denominator) or None
        Polynomial coefficients in ``s``, highest power first: ``(1,), (tau, 1)`` or ``(w_n^2,),
        (1, 2 zeta w_n, w_n^2)``; ``None`` for a static spool (``S = 1``). The play and the stop
        are not linearised (a play has no linearisation at a point: its gain is 1 or 0).
    """
    if params.spool_dynamics == "first_order":
        return (1.0,), (params.spool_time_constant, 1.0)
    if params.spool_dynamics == "second_order":
        wn = 2 * math.pi * params.spool_natural_frequency
        return (wn * wn,), (1.0, 2 * params.spool_damping * wn, wn * wn)
    return None
