"""Shared numerics: orifice flow, the fixed-step RK4 stage, event location, substep counts.

Every component that needs one of these uses this implementation (CONVENTIONS: shared
numerics once).

Orifice flow (thesis eq 51-52) is ``q = Cd*w*x*sqrt(2*dp/rho)``. Its conductance
``dq/d(dp)`` is infinite at ``dp = 0``, which makes the pressure ODEs behind it infinitely stiff
where a port pressure crosses the supply or tank pressure. It is regularised as

    q = K * dp / (dp^2 + dp_t^2)^(1/4),   K = Cd*w*x*sqrt(2/rho),

which equals ``K*sign(dp)*sqrt(|dp|)`` to a relative ``dp_t^2/(4*dp^2)`` for ``|dp| >> dp_t``,
is linear with conductance ``K/sqrt(dp_t)`` near zero, smooth, odd and strictly increasing.
"""

from __future__ import annotations

from typing import Callable, Sequence

import cython
from cython.cimports.libc.math import ceil, sqrt

from .interface import StepError

Vector = list

if not cython.compiled:  # compiled: numerics.pxd declares State, four doubles as a C tuple
    State = tuple


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def orifice_flow(k: cython.double, dp: cython.double, dp_t: cython.double) -> cython.double:
    """Regularised orifice flow (thesis eq 51-52; the regularisation in the module docstring).

    Parameters
    ----------
    k : float
        [m^3/(s*Pa^0.5)] the flow coefficient ``Cd w x sqrt(2/rho)``.
    dp : float
        [Pa] the pressure drop across the orifice.
    dp_t : float
        [Pa] the transition pressure, below which the flow turns linear.

    Returns
    -------
    float
        [m^3/s] ``k dp / (dp^2 + dp_t^2)^(1/4)``, with the sign of ``dp``.
    """
    return k * dp / sqrt(sqrt(dp * dp + dp_t * dp_t))


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def orifice_conductance(k: cython.double, dp: cython.double, dp_t: cython.double) -> cython.double:
    """The derivative of :func:`orifice_flow` over the pressure drop.

    Parameters
    ----------
    k, dp, dp_t : float
        As for :func:`orifice_flow`.

    Returns
    -------
    float
        [m^3/(s*Pa)] ``d(orifice_flow)/d(dp)``, always > 0 for ``k > 0``.
    """
    s: cython.double = dp * dp + dp_t * dp_t
    return k * (0.5 * dp * dp + dp_t * dp_t) / (s * sqrt(sqrt(s)))


RK4_STIFFNESS_TARGET = 0.5
"""Largest ``|lambda|*tau`` a substep may take. RK4 is stable to 2.78 on the real axis; at 0.5
its one-step growth factor for the fastest mode is within 5e-4 of ``exp(-0.5)``. On the pulse
test, 0.5 and 0.25 differ from 0.02 by the same 2e-5 of the peak velocity."""


_TARGET = RK4_STIFFNESS_TARGET  # the same, a C double compiled (numerics.pxd)
MAX_SUBSTEPS = 1000
"""The most RK4 substeps one communication step may take. A component that needs more is far
stiffer than any physical one at these steps (a mass of micrograms, a volume of a cubic
millimetre): RK4 with fewer would be unstable, so the step is refused instead."""
_MAX_SUBSTEPS = MAX_SUBSTEPS  # the same, a C int compiled (numerics.pxd)


def substeps(h: float, rate: float, limit: int = MAX_SUBSTEPS) -> int:
    """Number of RK4 substeps for a step of an ODE, from its fastest rate.

    Parameters
    ----------
    h : float
        [s] the step.
    rate : float
        [1/s] the fastest rate of the ODE (the largest eigenvalue magnitude).
    limit : int, optional
        The most substeps allowed (default :data:`MAX_SUBSTEPS`).

    Returns
    -------
    int
        ``ceil(h*rate/RK4_STIFFNESS_TARGET)``, at least one.

    Raises
    ------
    StepError
        If that is more than ``limit``; the message says why.
    """
    n = substep_count(h, rate, limit)
    if n < 0:
        need = h * rate / RK4_STIFFNESS_TARGET
        raise StepError(f"its dynamics are too fast for the step: the fastest rate {rate:.3g} 1/s needs "
                        f"{need:.3g} RK4 substeps of the step {h:.3g} s (at most {limit}); a parameter (a mass, "
                        f"a volume, a leakage, a Stribeck velocity) is far outside its physical range")
    return n


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def substep_count(h: cython.double, rate: cython.double, limit: cython.int) -> cython.int:
    """:func:`substeps` without the error: ``-1`` where it would raise (for compiled steps)."""
    if not rate > 0:
        return 1
    need: cython.double = h * rate / _TARGET
    if not need <= limit:
        return -1
    n: cython.int = cython.cast(cython.int, ceil(need))
    return n if n > 1 else 1


def locate_crossing(g: Callable[[float], float], lo: float, hi: float, g_lo: float, g_hi: float,
                    tol: float) -> float:
    """The first ``s`` in ``(lo, hi]`` past which ``g`` has taken the sign of ``g_hi``.

    ``g_lo = g(lo)`` is on the "before" side (it may be zero: an event that starts exactly at
    ``lo`` is not taken as having happened there); ``g_hi = g(hi)`` is on the "after" side or zero.
    Uses the Illinois variant of regula falsi, which converges superlinearly and never leaves the
    bracket, to a bracket no wider than ``tol`` (:func:`crossing`, for a compiled :class:`Crossing`).

    Parameters
    ----------
    g : callable
        ``g(s)``, the event function.
    lo, hi : float
        The bracket.
    g_lo, g_hi : float
        ``g(lo)`` and ``g(hi)``.
    tol : float
        The widest bracket to stop at (in the unit of ``s``).

    Returns
    -------
    float
        The bracket's far end, where the event has happened.
    """
    return crossing(_Callable(g), lo, hi, g_lo, g_hi, tol)


@cython.cclass
class Crossing:
    """An event function ``g(s)`` for :func:`crossing`: a compiled model's subclass implements
    ``_g`` (without Python); :func:`locate_crossing` wraps a Python callable."""

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1.0, check=True)
    def _g(self, s: cython.double) -> cython.double:
        return 0.0


@cython.cclass
class _Callable(Crossing):
    """A Python callable as a :class:`Crossing`."""

    def __init__(self, g: Callable[[float], float]):
        self.g = g

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(-1.0, check=True)
    def _g(self, s: cython.double) -> cython.double:
        with cython.gil:
            return self.g(s)


@cython.ccall
@cython.nogil
@cython.exceptval(-1.0, check=True)
def crossing(event: Crossing, lo: cython.double, hi: cython.double, g_lo: cython.double, g_hi: cython.double,
             tol: cython.double) -> cython.double:
    """:func:`locate_crossing` of ``event._g``: the one implementation of the Illinois iteration."""
    if g_hi == 0.0:
        return hi
    after_positive: cython.bint = g_hi > 0
    side: cython.int = 0
    s: cython.double
    gs: cython.double
    i: cython.int
    for i in range(200):
        if hi - lo <= tol:
            break
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        gs = event._g(s)
        if gs == 0.0:
            return s
        if (gs > 0) == after_positive:
            hi, g_hi = s, gs
            if side == -1:
                g_lo *= 0.5
            side = -1
        else:
            lo, g_lo = s, gs
            if side == 1:
                g_hi *= 0.5
            side = 1
    return hi


@cython.cclass
class Ode(Crossing):
    """An ODE ``dy/ds = f(s, y)`` of at most four states, for the one classical RK4 (:meth:`_rk4`)
    and its substeps sized from the stiffness (:meth:`_solve`). A model's subclass implements
    ``_rhs`` (an unused state's derivative 0) and ``_rate``; it is a :class:`Crossing` too, so that
    a subclass can locate an event in its own solution (``_g``).

    Attributes
    ----------
    end : State
        The state where the last :meth:`_solve` ended.
    fault_h, fault_rate : float
        [s], [1/s] where a :meth:`_solve` failed: the rest of the step and the rate that needs
        more substeps than allowed.
    """

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rhs(self, s: cython.double, y: State) -> State:
        """``f(s, y)``."""
        return (0.0, 0.0, 0.0, 0.0)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rate(self, y: State) -> cython.double:
        """[1/s] the fastest rate (the largest eigenvalue magnitude) at ``y``."""
        return 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rk4(self, s: cython.double, y: State, tau: cython.double) -> State:
        """One classical Runge-Kutta step of length ``tau`` from ``(s, y)``: k1..k4 evaluated in
        order (the thesis's RK4 routines use a stage before computing it, DESIGN section 6)."""
        half: cython.double = 0.5 * tau
        k1: State = self._rhs(s, y)
        k2: State = self._rhs(s + half, (y[0] + half * k1[0], y[1] + half * k1[1], y[2] + half * k1[2],
                                         y[3] + half * k1[3]))
        k3: State = self._rhs(s + half, (y[0] + half * k2[0], y[1] + half * k2[1], y[2] + half * k2[2],
                                         y[3] + half * k2[3]))
        k4: State = self._rhs(s + tau, (y[0] + tau * k3[0], y[1] + tau * k3[1], y[2] + tau * k3[2],
                                        y[3] + tau * k3[3]))
        sixth: cython.double = tau / 6.0
        return (y[0] + sixth * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                y[1] + sixth * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                y[2] + sixth * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
                y[3] + sixth * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _solve(self, y: State, h: cython.double) -> cython.int:
        """Integrate from ``s = 0`` to ``h`` into :attr:`end`: before each substep the count for
        the rest of the step is :func:`substeps` of the rate there, so that the substeps follow
        the stiffness as it changes within the step (an orifice near zero pressure drop is far
        stiffer than at its working point); the last substep ends exactly at ``h``. 0, or -1
        where the stiffness needs more than :data:`MAX_SUBSTEPS` (:attr:`fault_h`, :attr:`fault_rate`)."""
        s: cython.double = 0.0
        remaining: cython.double = h
        while True:
            rate: cython.double = self._rate(y)
            n: cython.int = substep_count(remaining, rate, _MAX_SUBSTEPS)
            if n < 0:
                self.fault_h, self.fault_rate = remaining, rate
                return -1
            if n == 1:
                self.end = self._rk4(s, y, remaining)
                return 0
            tau: cython.double = remaining / n
            y = self._rk4(s, y, tau)
            s += tau
            remaining = h - s


def rk4_step(f: Callable[[float, Sequence[float]], Sequence[float]], s: float, y: Sequence[float],
             tau: float) -> Vector:
    """One step of :meth:`Ode._rk4` for a derivative ``f(s, y)`` in Python, of at most four states.

    Parameters
    ----------
    f : callable
        ``f(s, y)``, the derivative, a sequence as long as ``y``.
    s : float
        The independent variable at the start.
    y : sequence of float
        The state at ``s``.
    tau : float
        The step length.

    Returns
    -------
    list of float
        The state at ``s + tau``.
    """
    return _CallableOde(f, len(y)).rk4(s, y, tau)


@cython.cclass
class _CallableOde(Ode):
    """A Python derivative of ``n <= 4`` states as an :class:`Ode`."""

    def __init__(self, f: Callable[[float, Sequence[float]], Sequence[float]], n: int):
        if not 0 < n <= 4:
            raise ValueError(f"an Ode has one to four states, not {n}")
        self.f, self.n = f, n

    def rk4(self, s: float, y: Sequence[float], tau: float) -> Vector:
        padded = tuple(y) + (0.0,) * (4 - self.n)
        return list(self._rk4(s, padded, tau))[:self.n]

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _rhs(self, s: cython.double, y: State) -> State:
        with cython.gil:
            d = list(self.f(s, list(y)[:self.n])) + [0.0] * (4 - self.n)
            return (d[0], d[1], d[2], d[3])


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def numpy_sum(a: cython.double[::1]) -> cython.double:
    """``float(a.sum())`` as numpy adds (its pairwise summation: 8 partial sums per block of up
    to 128, halves above), so that the compiled step gives the pure path's cavity volume to the bit."""
    return _pairwise(a, 0, a.shape[0]) if a.shape[0] > 0 else 0.0


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _pairwise(a: cython.double[::1], start: cython.Py_ssize_t, n: cython.Py_ssize_t) -> cython.double:
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    res: cython.double
    if n < 8:
        res = -0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    if n <= 128:
        r0: cython.double = a[start]
        r1: cython.double = a[start + 1]
        r2: cython.double = a[start + 2]
        r3: cython.double = a[start + 3]
        r4: cython.double = a[start + 4]
        r5: cython.double = a[start + 5]
        r6: cython.double = a[start + 6]
        r7: cython.double = a[start + 7]
        i = 8
        while i < n - n % 8:
            j = start + i
            r0 += a[j]
            r1 += a[j + 1]
            r2 += a[j + 2]
            r3 += a[j + 3]
            r4 += a[j + 4]
            r5 += a[j + 5]
            r6 += a[j + 6]
            r7 += a[j + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[start + i]
            i += 1
        return res
    half: cython.Py_ssize_t = n // 2
    half -= half % 8
    return _pairwise(a, start, half) + _pairwise(a, start + half, n - half)
