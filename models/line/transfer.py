"""The transfer matrix of a line (thesis eq 17) and the responses of a line alone.

Each line is the four-pole

    [p2; Q2] = [[cosh(G L), -Zc sinh(G L)], [-sinh(G L)/Zc, cosh(G L)]] [p1; Q1]

between its ends, with ``G`` and ``Zc`` from one of three line models:

- ``"lossless"`` (eq 104-106): ``G = s/c0``, ``Zc = rho c0 / A``;
- ``"laminar"``: the exact laminar line (the "distributed friction" model the thesis names but
  does not use), ``G = (s/c0) sqrt(N)``, ``Zc = (rho c0/A) sqrt(N)``, ``N(s) = -J0(x)/J2(x)``,
  ``x = j r sqrt(s/nu)``. ``N -> 1`` at high frequency (lossless) and ``G Zc -> 128 mu/(pi D^4)``
  at zero frequency (Poiseuille);
- ``"lumped"``: ``[[1, 0], [-s C, 1]]``, only the line's capacitance ``C = A L/beta``.

:mod:`models.linear` puts the four-poles into the linearised servo system.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from .parameters import LineParameters

LINE_MODELS = ("lossless", "laminar", "lumped")


def line_constants(line: LineParameters, s: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """The line's propagation operator and characteristic impedance.

    Parameters
    ----------
    line : LineParameters
        The line.
    s : array_like
        [1/s] Laplace variable(s).
    model : str
        ``"lossless"`` or ``"laminar"`` (module docstring).

    Returns
    -------
    G, Zc : numpy.ndarray
        ``G(s)`` [1/m] and ``Zc(s)`` [Pa s/m^3].

    Raises
    ------
    ValueError
        For another model (``"lumped"`` has no propagation constant).
    """
    s = np.asarray(s, dtype=complex)
    z0 = line.density * line.wave_speed / line.area
    if model == "lossless":
        return s / line.wave_speed, np.full_like(s, z0)
    if model == "laminar":
        n = laminar_n(s, line.diameter / 2, line.viscosity / line.density)
        root = np.sqrt(n)
        return s / line.wave_speed * root, z0 * root
    raise ValueError(f"line model {model!r} has no propagation constant (models: lossless, laminar)")


def laminar_n(s: np.ndarray, radius: float, nu: float) -> np.ndarray:
    """The laminar line's frequency-dependent factor ``N(s) = -J0(x)/J2(x)``, ``x = j r sqrt(s/nu)``.

    ``N -> 1`` at high frequency, ``8 nu/(r^2 s)`` at low. Exponentially scaled Bessel functions
    keep the ratio finite at high frequency.

    Parameters
    ----------
    s : array_like
        [1/s] Laplace variable(s).
    radius : float
        [m] the tube's inner radius ``r``.
    nu : float
        [m^2/s] kinematic viscosity (0: ``N = 1``, lossless).

    Returns
    -------
    numpy.ndarray
        ``N(s)``, complex.
    """
    s = np.asarray(s, dtype=complex)
    if nu == 0:
        return np.ones_like(s)
    x = 1j * radius * np.sqrt(s / nu)
    return -special.jve(0, x) / special.jve(2, x)


def four_pole(line: LineParameters, s: np.ndarray, model: str) -> np.ndarray:
    """The line's transfer matrix (eq 17) from end a to end b, flow positive from a towards b.

    Parameters
    ----------
    line : LineParameters
        The line, of length ``L``.
    s : array_like
        [1/s] Laplace variable(s), e.g. ``j w``.
    model : str
        One of :data:`LINE_MODELS`.

    Returns
    -------
    numpy.ndarray
        Shape ``s.shape + (2, 2)``: ``[p_b; Q_b] = T [p_a; Q_a]``.
    """
    s = np.asarray(s, dtype=complex)
    t = np.empty(s.shape + (2, 2), dtype=complex)
    if model == "lumped":
        t[..., 0, 0] = 1.0
        t[..., 0, 1] = 0.0
        t[..., 1, 0] = -s * line.volume / line.bulk_modulus
        t[..., 1, 1] = 1.0
        return t
    g, zc = line_constants(line, s, model)
    gl = g * line.length
    ch, sh = np.cosh(gl), np.sinh(gl)
    t[..., 0, 0] = ch
    t[..., 0, 1] = -zc * sh
    t[..., 1, 0] = -sh / zc
    t[..., 1, 1] = ch
    return t


def blocked_line_response(line: LineParameters, frequency_hz: np.ndarray, model: str = "laminar") -> np.ndarray:
    """The response of a line driven in pressure at end a with end b blocked.

    Parameters
    ----------
    line : LineParameters
        The line.
    frequency_hz : array_like
        [Hz] the frequencies.
    model : str, optional
        One of :data:`LINE_MODELS` (default ``"laminar"``).

    Returns
    -------
    numpy.ndarray
        ``p_b/p_a = 1/T11``; its resonances sit at ``(2k - 1) c0 / (4 L)``.
    """
    s = 2j * math.pi * np.asarray(frequency_hz, dtype=float)
    return 1.0 / four_pole(line, s, model)[..., 0, 0]


def inverse_laplace(transform, t_end: float, samples: int = 2**16, decay: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """``f(t)`` on ``[0, 4 t_end)`` from its Laplace transform ``transform(s)`` (vectorised), by
    the FFT along ``s = sigma + j w`` (a damping shift): ``f(t) = e^(sigma t)/(2 pi) int F(sigma
    + j w) e^(j w t) dw`` on a grid of ``samples`` points over ``T = 4 t_end``, with ``sigma =
    decay / T`` so that the wrap-around of later times is damped by ``e^-decay`` (4.5e-5) and
    Lanczos sigma factors against Gibbs' overshoot at jumps. Only ``t <= t_end`` is accurate
    (``e^(sigma t)`` amplifies the wrap-around towards the end of the grid).

    Parameters
    ----------
    transform : callable
        ``F(s)``, vectorised over complex ``s``.
    t_end : float
        The last time wanted (in the unit of ``1/s``).
    samples : int, optional
        Grid points over ``4 t_end`` (default ``2**16``).
    decay : float, optional
        ``sigma T`` (default 10).

    Returns
    -------
    t, f : numpy.ndarray
        The grid over ``[0, 4 t_end)`` and ``f(t)`` on it.
    """
    period = 4.0 * t_end
    sigma = decay / period
    k = np.arange(samples // 2 + 1)
    s = sigma + 2j * math.pi * k / period
    spectrum = transform(s) * np.sinc(k / (samples // 2 + 1))
    t = np.arange(samples) * period / samples
    return t, np.fft.irfft(spectrum, n=samples) * samples / period * np.exp(sigma * t)


def blocked_line_step(line: LineParameters, t_end: float, model: str = "laminar",
                      samples: int = 2**18) -> tuple[np.ndarray, np.ndarray]:
    """Far-end pressure of a line blocked at end b after a unit pressure step at end a at ``t = 0``.

    Parameters
    ----------
    line : LineParameters
        The line.
    t_end : float
        [s] the last time wanted.
    model : str, optional
        One of :data:`LINE_MODELS` (default ``"laminar"``).
    samples : int, optional
        Grid points of :func:`inverse_laplace` (default ``2**18``).

    Returns
    -------
    t, p : numpy.ndarray
        [s] and [-]: the inverse transform of ``1/(s T11(s))``, for ``t <= t_end``.
    """
    t, p = inverse_laplace(lambda s: 1.0 / (s * four_pole(line, s, model)[..., 0, 0]), t_end, samples)
    keep = t <= t_end
    return t[keep], p[keep]
