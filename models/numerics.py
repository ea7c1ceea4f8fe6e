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


def rk4_step(f: Callable[[float, Sequence[float]], Sequence[float]], s: float, y: Sequence[float],
             tau: float) -> Vector:
    """One classical Runge-Kutta step of length ``tau`` for ``dy/ds = f(s, y)`` from ``(s, y)``.

    (The thesis's RK4 routines use a stage before computing it (DESIGN section 6); this one
    evaluates k1..k4 in order.)

    Parameters
    ----------
    f : callable
        ``f(s, y)``, the derivative, a sequence as long as ``y``.
    s : float
        The independent variable at the start (a time within the step, s).
    y : sequence of float
        The state at ``s``.
    tau : float
        The step length.

    Returns
    -------
    list of float
        The state at ``s + tau``.
    """
    k1 = f(s, y)
    half = 0.5 * tau
    k2 = f(s + half, [a + half * b for a, b in zip(y, k1)])
    k3 = f(s + half, [a + half * b for a, b in zip(y, k2)])
    k4 = f(s + tau, [a + tau * b for a, b in zip(y, k3)])
    sixth = tau / 6.0
    return [a + sixth * (b1 + 2.0 * b2 + 2.0 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]


RK4_STIFFNESS_TARGET = 0.5
"""Largest ``|lambda|*tau`` a substep may take. RK4 is stable to 2.78 on the real axis; at 0.5
its one-step growth factor for the fastest mode is within 5e-4 of ``exp(-0.5)``. On the pulse
test, 0.5 and 0.25 differ from 0.02 by the same 2e-5 of the peak velocity."""


_TARGET = RK4_STIFFNESS_TARGET  # the same, a C double compiled (numerics.pxd)
MAX_SUBSTEPS = 1000
"""The most RK4 substeps one communication step may take. A component that needs more is far
stiffer than any physical one at these steps (a mass of micrograms, a volume of a cubic
millimetre): RK4 with fewer would be unstable, so the step is refused instead."""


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


def integrate(f: Callable[[float, Sequence[float]], Sequence[float]], rate: Callable[[Sequence[float]], float],
              y: Sequence[float], h: float) -> Vector:
    """Integrate ``dy/ds = f(s, y)`` over ``s`` from 0 to ``h`` with RK4 substeps sized from
    the stiffness.

    Before each substep the count for the rest of the step is ``substeps(remaining,
    rate(y))``, so the substeps follow the stiffness as it changes within the step (an orifice
    near zero pressure drop is far stiffer than one at its working point). The last substep
    ends exactly at ``h``.

    Parameters
    ----------
    f : callable
        ``f(s, y)``, the derivative.
    rate : callable
        ``rate(y)`` [1/s], the fastest rate at the state ``y``.
    y : sequence of float
        The state at ``s = 0``.
    h : float
        [s] the step.

    Returns
    -------
    list of float
        The state at ``s = h``.

    Raises
    ------
    StepError
        If the stiffness needs more than :data:`MAX_SUBSTEPS` substeps (:func:`substeps`).
    """
    s, remaining = 0.0, h
    while True:
        n = substeps(remaining, rate(y))
        if n == 1:
            return rk4_step(f, s, y, remaining)
        tau = remaining / n
        y = rk4_step(f, s, y, tau)
        s += tau
        remaining = h - s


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
