"""Unsteady laminar wall friction: Zielke's weighting function as a sum of exponentials.

Zielke (1968) writes the wall shear of laminar pipe flow as the steady value plus a convolution
of the flow's acceleration with a weighting function W. As a pressure gradient, for a line of
radius r, kinematic viscosity nu and steady resistance per length R = 8 mu/(pi r^4):

    f(t) = R Q(t) + (R/2) int_0^t W(nu (t - u)/r^2) dQ/dt(u) du.

With W(tau) = sum_k m_k exp(-n_k tau), each term is a state y_k = int m_k exp(-n_k (tau - u))
dQ/du du that a step of ``dtau = nu h / r^2`` advances exactly for dQ/dt constant over the step
(Trikha 1975's recursion, in the form that stays exact for n_k dtau >> 1):

    y_k <- a_k y_k + b_k (Q_new - Q_old),   a_k = exp(-n_k dtau),   b_k = m_k (1 - a_k)/(n_k dtau),

so the cost per step is constant. The exact transform (Zielke; in dimensionless s = s r^2/nu,
``N(s) = -J0(x)/J2(x)``, ``x = j sqrt(s)``) is ``W_hat(s) = (s (N - 1) - 8)/(4 s)``, and
W_hat(s) = sum_k 1/(s + j_{2,k}^2) exactly (j_{2,k} the zeros of J2), which is Zielke's own
series for tau > 0.02 (e^-26.3744 tau + e^-70.8493 tau + ...).

Coefficient sets (``weighting`` of the line):

- ``trikha``: Trikha (1975), "An efficient method for simulating frequency-dependent friction in
  transient liquid flow", J. Fluids Eng. 97: three terms, n = 26.4, 200, 8000; m = 1, 8.1, 40.
  Made for the long-time part of W: its transform is within 1.2 % of the exact one up to
  s = 10 and up to 31 % off by s = 1000 (the test prints the worst error).
- ``zielke``: Zielke's exact series, the first K terms (n_k = j_{2,k}^2, m_k = 1) with K the
  smallest that makes n_K dtau >= ``ZIELKE_DECAY`` (the terms left out die within a small
  fraction of a step), and those left out lumped into one instantaneous term (their sum of
  1/n_k, i.e. their low-frequency value, an added inertia): the term count follows from the
  step, as in Vitkovsky et al. (2004, J. Hydraul. Eng. 130) and Johnston (2006).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WEIGHTINGS = ("zielke", "trikha")

TRIKHA = ((1.0, 8.1, 40.0), (26.4, 200.0, 8000.0))
"""(m_k, n_k) of Trikha (1975)."""

ZIELKE_DECAY = 30.0
"""The zielke set keeps the terms up to n_K dtau >= this (e^-30: gone within a step)."""
ZIELKE_MAX_TERMS = 400


@dataclass(frozen=True)
class Weighting:
    """W(tau) ~ sum m_k exp(-n_k tau) (+ an instantaneous term of weight ``tail``).

    Parameters
    ----------
    m, n : tuple of float
        The terms' weights ``m_k`` and decay rates ``n_k`` (in Zielke's dimensionless time).
    tail : float, optional
        Sum of ``m_k/n_k`` of the terms left out, taken as instantaneous (default 0).
    """

    m: tuple[float, ...]
    n: tuple[float, ...]
    tail: float = 0.0
    """Sum of m_k/n_k of the terms left out, taken as instantaneous (weight of dQ/dtau)."""

    def transform(self, s) -> np.ndarray:
        """The Laplace transform of the approximated W.

        Parameters
        ----------
        s : complex or array_like
            Where to evaluate it: dimensionless Laplace variable(s), ``s r^2/nu``, as
            :func:`exact_transform` takes them.

        Returns
        -------
        numpy.ndarray
            ``W_hat(s) = sum m_k/(s + n_k) + tail``.
        """
        s = np.asarray(s, dtype=complex)
        return sum(m / (s + n) for m, n in zip(self.m, self.n)) + self.tail

    def recursion(self, dtau: float) -> tuple[np.ndarray, np.ndarray]:
        """The coefficients of Trikha's recursion ``y_k <- a_k y_k + b_k (Q_new - Q_old)``.

        Parameters
        ----------
        dtau : float
            The step in Zielke's dimensionless time, ``nu h / r^2``.

        Returns
        -------
        a, b : numpy.ndarray
            ``a_k = exp(-n_k dtau)`` and ``b_k = m_k (1 - a_k)/(n_k dtau)``; the tail, if any,
            as one more term with ``a = 0``, ``b = tail/dtau``.
        """
        n, m = np.array(self.n), np.array(self.m)
        a = np.exp(-n * dtau)
        b = m * -np.expm1(-n * dtau) / (n * dtau)
        if self.tail:
            a, b = np.append(a, 0.0), np.append(b, self.tail / dtau)
        return a, b


def weighting(name: str, dtau: float) -> Weighting:
    """A coefficient set of the weighting function (see the module docstring).

    Parameters
    ----------
    name : str
        ``"zielke"`` (the exact series, its term count from the step) or ``"trikha"`` (Trikha
        1975, three terms).
    dtau : float
        The step in Zielke's dimensionless time, ``nu h / r^2``.

    Returns
    -------
    Weighting
        The terms, with the tail of the terms left out for ``"zielke"``.

    Raises
    ------
    ValueError
        If ``name`` is not one of :data:`WEIGHTINGS`.
    """
    if name == "trikha":
        return Weighting(*TRIKHA)
    if name != "zielke":
        raise ValueError(f"unknown weighting {name!r} (choices: {', '.join(WEIGHTINGS)})")
    from scipy.special import jn_zeros, polygamma

    need = ZIELKE_DECAY / dtau
    k = 5
    while True:
        zeros = jn_zeros(2, k) ** 2
        if zeros[-1] >= need or k >= ZIELKE_MAX_TERMS:
            break
        k = min(2 * k, ZIELKE_MAX_TERMS)
    count = int(min(np.searchsorted(zeros, need) + 1, len(zeros)))
    n = tuple(float(v) for v in zeros[:count])
    # sum over the zeros left out of 1/j_{2,k}^2, j_{2,k} ~ (k + 3/4) pi (McMahon): a trigamma
    tail = float(polygamma(1, count + 1.75)) / math.pi**2
    return Weighting(tuple(1.0 for _ in n), n, tail)


def exact_transform(s) -> np.ndarray:
    """Zielke's exact transform of the weighting function.

    Parameters
    ----------
    s : complex or array_like
        Dimensionless Laplace variable(s), ``s r^2/nu``.

    Returns
    -------
    numpy.ndarray
        ``W_hat(s) = (s (N - 1) - 8)/(4 s)``, ``N = -J0(x)/J2(x)``, ``x = j sqrt(s)``.
    """
    from scipy.special import jve

    s = np.asarray(s, dtype=complex)
    x = 1j * np.sqrt(s)
    # exponentially scaled Bessel functions: the scale factors cancel in the ratio
    big_n = -jve(0, x) / jve(2, x)
    return (s * (big_n - 1) - 8) / (4 * s)
