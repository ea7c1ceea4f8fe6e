"""System identification: pulse testing, resonances, orthogonal-projection parameter estimation.

**Pulse testing** (thesis eq 70-76, Appendix I). For an input pulse ``u(t)`` and the output
``y(t)`` it causes, ``G(jw) = Y(jw)/U(jw)`` with the Fourier integrals taken over the record by
the trapezoidal rule. An output that does not return to zero (a position after a velocity
pulse: an integrating system) is first corrected as in Appendix I: with
``K = y(T) / integral(u)``, ``y_c(t) = y(t) - K integral_0^t u``, and ``G = Y_c/U + K/(jw)``.
The response is trusted only where the input's spectrum is strong enough to divide by, by
default within 20 dB of ``|U(0)|`` (a trapezoid's spectrum has zeros; the thesis saw noise
there), and only up to the first zero of the input's spectrum, also one that falls between two
grid points (its phase jumps there by about pi: with a band of 40 dB and the grid up to the
Nyquist frequency, the 10-inch pulse test's band passed the trapezoid's zero at 250 Hz and found
resonances at 251 and 327 Hz that are the zero's). :data:`BAND_DB_RANGE` bounds the band: below
3 dB it is narrower than the input's half-power bandwidth, above 40 dB the division by the input
amplifies the record's errors more than a hundredfold. Resonances are the peaks of ``|G|`` (of ``|jw G|`` for an integrating system) in that
band; for each, the half-power frequencies ``f1 < f_r < f2`` give the damping exactly for a
second-order system: with ``q = (f2^2 - f1^2)/(f1^2 + f2^2)``,
``zeta = sqrt((1 - 1/sqrt(1 + q^2))/2)`` and ``f_n^2 = (f1^2 + f2^2)/(2 (1 - 2 zeta^2))``.
An input that does not return to zero (a step) has no Fourier integral over the record; then
input and output are differentiated first, ``G = (jw Y)/(jw U)``, which turns the step into a
pulse (and the output's final value into zero).

**Parameter estimation** (eq 77-78, 112-116, Appendix J). The second-order discrete model
(eq 113, 115) ``y(k) = -a1 y(k-1) - a2 y(k-2) + b u(k-1)``, i.e. ``b z/(z^2 + a1 z + a2)``, is
estimated by the orthogonal projection algorithm

    theta(k) = theta(k-1) + P phi (y(k) - phi' theta(k-1)) / (g + phi' P phi),
    P        = P - P phi phi' P / (g + phi' P phi),        phi = [-y(k-1), -y(k-2), u(k-1)],

with ``g = 1`` as eq 77-78 print it. (The program of Appendix J omits the 1: ``g = 0`` is the
exact projection of Goodwin and Sin, which fits noise-free data in three informative steps and
then stops, ``P`` having become singular; with the 1 the recursion is least squares, which keeps
averaging.) The data are scaled to unit peak first, so that ``P(0)`` means the same whatever the
units (the thesis worked in in/s and mA). ``P(0) = 1e6 I`` by default, a weak prior: the first
steps act as the exact projection and the estimate then averages the noise like least squares;
the thesis's ``P(0) = I`` weighs the initial estimate as much as a few samples, which biases the
result on a step response (whose excitation ends with its transient). A batch least-squares
fit of the same model is the cross-check.

Where ``P(0)`` is sound (:data:`P0_RANGE`, measured on the 10-inch pulse test, the 200-inch one
at 20 mA and the 5 mA step test, sampled at 1 ms and at 0.2 ms, against the batch fit): from
``1e3`` on the natural frequency and damping are within 1 % of it (at ``1e2`` the step test's
damping is 6 % off, at the thesis's 1 from 50 to 120 %, at ``1e-3`` the estimate hardly leaves the
initial one); up to ``1e14`` they are within 0.4 %, beyond that ``P`` loses its precision in the
subtraction (at ``1e16`` the step test's estimate is NaN; ``inf`` leaves the initial estimate).
With ``g = 0`` ``P(0)`` cancels out of the estimate: the update stops once ``phi'P phi`` has
fallen to rounding noise relative to ``P(0)`` (``P`` is then singular), so that the estimate is the
same from ``P(0) = 1e-100`` to ``1e100`` (:data:`EXACT_P0_RANGE`, where ``P(0)^2`` neither
underflows nor overflows). The initial estimate's ``a1``, ``a2`` are at most
:data:`MAX_INITIAL_A` in size: poles further than about 3 from the origin are no guess of a
sampled physical system. The continuous form (eq 112-116) is the impulse-invariant one the thesis
uses: poles ``p = ln(z)/h`` and residues scaled by ``1/h``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

HALF_POWER_DB = 10 * math.log10(2)
BAND_DB_RANGE = (3.0, 40.0)
"""[dB] the trusted band's depth below ``|U(0)|`` that the pulse test takes (module docstring)."""
P0_RANGE = (1e3, 1e14)
"""``P(0)`` of eq 77-78 (gain offset 1) where the estimate is sound (module docstring)."""
EXACT_P0_RANGE = (1e-100, 1e100)
"""``P(0)`` of the exact projection (gain offset 0), which cancels out of its estimate."""
MAX_INITIAL_A = 10.0
"""The largest ``|a1|``, ``|a2|`` of an initial estimate (module docstring)."""
SINGULAR = 1e-9
"""The exact projection stops once ``phi'P phi`` is below this fraction of ``P(0) phi'phi``."""


def fourier(t: np.ndarray, x: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``integral x(t) exp(-j w t) dt`` over the record for each ``w`` [rad/s] (trapezoidal rule,
    any sampling), i.e. ``A - jB`` of eq 73-74, of one signal ``x`` or of each column of ``x``
    (one exponential for all of them). Frequencies go in chunks of about 2e6 terms."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    chunk = max(1, 2_000_000 // len(t))
    weights = np.zeros_like(t)
    dt = np.diff(t)
    weights[:-1] += dt / 2
    weights[1:] += dt / 2
    wx = weights * x if x.ndim == 1 else weights[:, None] * x
    out = np.empty((len(omega),) + x.shape[1:], dtype=complex)
    for start in range(0, len(omega), chunk):
        w = np.asarray(omega[start:start + chunk])[:, None]
        out[start:start + chunk] = np.exp(-1j * w * t[None, :]) @ wx
    return out


def _zero_between(uf: np.ndarray) -> np.ndarray:
    """Where the spectrum ``uf`` passes through a zero between a grid point and the one before:
    its phase step there is more than pi/2 off the typical step (a pulse's delay turns its phase
    steadily from one grid point to the next; a zero adds pi). A zero on a grid point counts too."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = uf[1:] / uf[:-1]
    turn = ratio / np.abs(ratio)
    known = np.isfinite(turn)
    typical = np.sum(turn[known]) if np.any(known) else 1.0
    off = np.ones(len(turn)) * np.pi
    off[known] = np.abs(np.angle(turn[known] * np.conj(typical)))
    return np.concatenate([[False], off > np.pi / 2])


def cumulative_integral(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``integral_0^t x`` at every sample (trapezoidal rule)."""
    return np.concatenate([[0.0], np.cumsum(np.diff(t) * (x[1:] + x[:-1]) / 2)])


@dataclass(frozen=True)
class Resonance:
    frequency_hz: float
    """Frequency of the peak."""
    peak_db: float
    natural_frequency_hz: float | None
    damping_ratio: float | None
    """From the half-power width (``None`` if a half-power point lies outside the band)."""
    half_power_hz: tuple[float, float] | None


@dataclass(frozen=True)
class FrequencyResponse:
    """A pulse-test frequency response on a grid, with the band it can be trusted in."""

    frequency_hz: np.ndarray
    response: np.ndarray
    """``G(j 2 pi f)``, complex, in output units per input unit."""
    input_level_db: np.ndarray
    """``|U(f)| / |U(0)|`` in dB."""
    trusted: np.ndarray
    band_end_hz: float | None
    """First grid frequency outside the trusted band (``None``: the whole grid is trusted)."""
    integrating: bool
    integrator_gain: float = 0.0
    step_input: bool = False
    """The input was a step (input and output were differentiated)."""

    @property
    def magnitude_db(self) -> np.ndarray:
        return 20 * np.log10(np.abs(self.response))

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase [deg], continuous from the lowest frequency."""
        return np.degrees(np.unwrap(np.angle(self.response)))

    def band(self) -> "FrequencyResponse":
        """The response restricted to the trusted band."""
        keep = self.trusted
        return FrequencyResponse(self.frequency_hz[keep], self.response[keep], self.input_level_db[keep],
                                 self.trusted[keep], self.band_end_hz, self.integrating, self.integrator_gain,
                                 self.step_input)

    def resonances(self, min_prominence_db: float = 3.0) -> list[Resonance]:
        """Peaks of ``|G|`` (``|jw G|`` if integrating) in the trusted band, with half-power damping."""
        band = self.band()
        f = band.frequency_hz
        g = band.response * (2j * np.pi * f) if self.integrating else band.response
        mag = 20 * np.log10(np.abs(g))
        found = []
        peaks, _ = signal.find_peaks(mag, prominence=min_prominence_db)
        for k in peaks:
            f1 = _crossing(f, mag, k, -1, mag[k] - HALF_POWER_DB)
            f2 = _crossing(f, mag, k, +1, mag[k] - HALF_POWER_DB)
            fr = _refine_peak(f, mag, k)
            if f1 is None or f2 is None:
                found.append(Resonance(fr, float(mag[k]), None, None, None))
                continue
            zeta, fn = half_power_damping(f1, f2)
            found.append(Resonance(fr, float(mag[k]), fn, zeta, (f1, f2)))
        return found


def half_power_damping(f1: float, f2: float) -> tuple[float, float]:
    """``(zeta, f_n)`` of the second-order system whose half-power frequencies are ``f1 < f2``."""
    q = (f2 * f2 - f1 * f1) / (f1 * f1 + f2 * f2)
    zeta = math.sqrt((1 - 1 / math.sqrt(1 + q * q)) / 2)
    fn = math.sqrt((f1 * f1 + f2 * f2) / (2 * (1 - 2 * zeta * zeta)))
    return zeta, fn


def _crossing(f, mag, k, direction, level):
    """Where ``mag`` falls to ``level`` going from index ``k`` in ``direction`` (linear interpolation)."""
    j = k
    while 0 <= j + direction < len(mag):
        nxt = j + direction
        if mag[nxt] <= level:
            frac = (mag[j] - level) / (mag[j] - mag[nxt])
            return float(f[j] + frac * (f[nxt] - f[j]))
        j = nxt
    return None


def _refine_peak(f, mag, k):
    if 0 < k < len(mag) - 1:
        a, b, c = mag[k - 1], mag[k], mag[k + 1]
        denominator = a - 2 * b + c
        if denominator != 0:
            return float(f[k] + 0.5 * (a - c) / denominator * (f[k + 1] - f[k - 1]) / 2)
    return float(f[k])


def pulse_test(t: np.ndarray, u: np.ndarray, y: np.ndarray, frequency_hz: np.ndarray | None = None,
               band_db: float = 20.0, integrating: bool | None = None) -> FrequencyResponse:
    """The frequency response ``Y/U`` of a pulse test (see the module docstring).

    ``frequency_hz`` defaults to 1000 points up to a quarter of the sampling rate or 1 kHz;
    ``integrating=None`` decides from the record: the output ends away from zero (more than
    1e-3 of its peak) while the input has returned to it. An input that ends away from zero is a
    step (see the module docstring).
    """
    t, u, y = (np.asarray(a, dtype=float) for a in (t, u, y))
    if frequency_hz is None:
        f_max = min(1000.0, 0.25 / float(np.median(np.diff(t))))
        frequency_hz = np.linspace(f_max / 1000, f_max, 1000)
    f = np.asarray(frequency_hz, dtype=float)
    if np.any(f <= 0):
        raise ValueError("pulse-test frequencies must be positive")
    if u[0] != 0:  # the record starts on the input's jump: the system was at rest before it
        t = np.concatenate([[2 * t[0] - t[1]], t])
        u = np.concatenate([[0.0], u])
        y = np.concatenate([[y[0]], y])
    stepped = abs(u[-1]) > 1e-3 * np.max(np.abs(u))
    if stepped:  # a step: its derivative is a pulse, and the ratio of derivatives is G
        u, y = np.gradient(u, t), np.gradient(y, t)
        integrating = False
    u_area = float(cumulative_integral(t, u)[-1])
    if integrating is None:
        integrating = bool(abs(y[-1]) > 1e-3 * np.max(np.abs(y)))
    gain = 0.0
    if integrating:
        if u_area == 0:
            raise ValueError("an integrating output needs an input with a non-zero area")
        gain = y[-1] / u_area
        y = y - gain * cumulative_integral(t, u)
    w = 2 * np.pi * f
    uf, yf = fourier(t, np.column_stack([u, y]), w).T
    g = yf / uf
    if integrating:
        g = g + gain / (1j * w)
    reference = abs(u_area) if u_area != 0 else float(np.max(np.abs(uf)))
    with np.errstate(divide="ignore"):  # an exact zero of the input's spectrum: -inf dB, outside
        level = 20 * np.log10(np.abs(uf) / reference)
    trusted = (level >= -band_db) & ~_zero_between(uf)
    outside = np.nonzero(~trusted)[0]
    band_end = float(f[outside[0]]) if len(outside) else None
    if len(outside):
        trusted[outside[0]:] = False  # the band is contiguous from the low end
    return FrequencyResponse(f, g, level, trusted, band_end, bool(integrating), float(gain), bool(stepped))


# --- parameter estimation ----------------------------------------------------------------------

@dataclass(frozen=True)
class ContinuousModel:
    """``numerator(s)/denominator(s)`` with its poles and second-order figures."""

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    poles: tuple[complex, ...]

    @property
    def natural_frequency_hz(self) -> float:
        return math.sqrt(abs(self.poles[0] * self.poles[1])) / (2 * math.pi)

    @property
    def damping_ratio(self) -> float:
        wn = math.sqrt(abs(self.poles[0] * self.poles[1]))
        return float(-(self.poles[0] + self.poles[1]).real / (2 * wn))

    def lti(self) -> signal.TransferFunction:
        return signal.TransferFunction(self.numerator, self.denominator)


@dataclass(frozen=True)
class DiscreteModel:
    """``b z / (z^2 + a1 z + a2)`` at the step ``h``: ``y(k) = -a1 y(k-1) - a2 y(k-2) + b u(k-1)``."""

    a1: float
    a2: float
    b: float
    h: float

    def simulate(self, u: np.ndarray) -> np.ndarray:
        """The model's output for the input samples ``u`` from rest."""
        return signal.lfilter([0.0, self.b], [1.0, self.a1, self.a2], np.asarray(u, dtype=float))

    def continuous(self) -> ContinuousModel:
        """The impulse-invariant continuous model (eq 112-116): ``p = ln(z)/h``, residues / h."""
        z1, z2 = np.roots([1.0, self.a1, self.a2]).astype(complex)
        if min(abs(z1), abs(z2)) == 0 or (abs(z1.imag) < 1e-15 and z1.real < 0) or (
                abs(z2.imag) < 1e-15 and z2.real < 0):
            raise ValueError(f"the discrete poles {z1:.4g}, {z2:.4g} have no continuous counterpart (a pole "
                             f"on the negative real axis or at zero)")
        p1, p2 = np.log(z1) / self.h, np.log(z2) / self.h
        ratio = (p1 - p2) / (z1 - z2) if abs(z1 - z2) > 1e-12 else 1 / (self.h * z1)
        k = float((self.b * ratio / self.h).real)
        den = (1.0, float((-(p1 + p2)).real), float((p1 * p2).real))
        return ContinuousModel((k,), den, (complex(p1), complex(p2)))


@dataclass(frozen=True)
class Estimation:
    model: DiscreteModel
    history: np.ndarray = field(repr=False)
    """One row ``(a1, a2, b)`` per sample used, the first the initial estimate (as Table IX)."""


def sample(t: np.ndarray, x: np.ndarray, h: float, start: float = 0.0) -> np.ndarray:
    """``x`` at ``start, start + h, ...`` within the record (linear interpolation)."""
    n = int(math.floor((t[-1] - start) / h + 1e-9)) + 1
    return np.interp(start + h * np.arange(n), t, x)


def _regressors(y, u):
    return np.column_stack([-y[1:-1], -y[:-2], u[1:-1]]), y[2:]


def orthogonal_projection(y: np.ndarray, u: np.ndarray, h: float, initial=(-2.0, 0.93, 0.0),
                          p0: float | np.ndarray = 1e6, gain_offset: float = 1.0) -> Estimation:
    """Estimate ``(a1, a2, b)`` from samples ``y``, ``u`` at step ``h`` (see the module docstring).

    ``initial`` is the initial estimate in the data's units (the thesis, Appendix J, starts from
    ``a1 = -2``, ``a2 = 0.93``), ``p0`` is ``P(0)`` (a scalar times the identity, or a 3x3
    matrix) for the data scaled to unit peak, and ``gain_offset`` is the 1 of eq 77-78 (0: the
    exact projection of Appendix J's program, which stops updating once ``phi'P phi`` is below
    :data:`SINGULAR` times ``P(0) phi'phi``, ``P`` having become singular; before 2026-12 it
    stopped below an absolute 1e-12 and went on dividing rounding noise at a large ``P(0)``: 101.9
    Hz at ``P(0) = 1e6`` against 69.1 Hz at ``1e2`` and below on the 10-inch pulse test).
    """
    y, u = np.asarray(y, dtype=float), np.asarray(u, dtype=float)
    ys, us = float(np.max(np.abs(y))) or 1.0, float(np.max(np.abs(u))) or 1.0
    scale = np.array([1.0, 1.0, ys / us])  # b in scaled units is b * us / ys
    phi_all, target = _regressors(y / ys, u / us)
    theta = np.asarray(initial, dtype=float) / scale
    p = np.eye(3) * p0 if np.isscalar(p0) else np.array(p0, dtype=float)
    prior = float(np.trace(p)) / 3
    history = [theta * scale]
    for phi, yk in zip(phi_all, target):
        p_phi = p @ phi
        denominator = gain_offset + phi @ p_phi
        if denominator > (1e-12 if gain_offset else SINGULAR * prior * (phi @ phi)):
            theta = theta + p_phi * (yk - phi @ theta) / denominator
            p = p - np.outer(p_phi, p_phi) / denominator
        history.append(theta * scale)
    history = np.array(history)
    return Estimation(DiscreteModel(*history[-1], h), history)


def least_squares(y: np.ndarray, u: np.ndarray, h: float) -> DiscreteModel:
    """The batch least-squares fit of the same model, the cross-check of the recursive estimate."""
    phi, target = _regressors(np.asarray(y, dtype=float), np.asarray(u, dtype=float))
    theta, *_ = np.linalg.lstsq(phi, target, rcond=None)
    return DiscreteModel(*map(float, theta), h)


def second_order_step(t: np.ndarray, y: np.ndarray, step_time: float, amplitude: float) -> ContinuousModel:
    """The model ``b/(s^2 + a1 s + a0)`` whose response to a step of ``amplitude`` at ``step_time``
    fits ``y(t)`` best (least squares on the response itself, the output error): how the thesis
    identified its rig (Figures 94-95, eqs 128-129). Started from the response's final value and
    rise; the poles of an overdamped fit are real."""
    from scipy.optimize import least_squares as fit

    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    after = t >= step_time
    gain = float(y[-1]) / amplitude or 1.0
    rise = t[after][np.argmax(np.abs(y[after]) >= 0.63 * abs(y[-1]))] - step_time if after.any() else 0.1
    wn0 = 2.0 / max(rise, 1e-6)

    def response(p):  # p = log(wn), log(zeta), gain
        wn, zeta = math.exp(p[0]), math.exp(p[1])
        out = np.zeros_like(y)
        _, out[after] = signal.step(signal.lti([p[2] * wn * wn], [1.0, 2 * zeta * wn, wn * wn]),
                                    T=t[after] - step_time)
        return amplitude * out

    found = fit(lambda p: response(p) - y, [math.log(wn0), 0.0, gain], method="lm")
    wn, zeta, k = math.exp(found.x[0]), math.exp(found.x[1]), float(found.x[2])
    poles = np.roots([1.0, 2 * zeta * wn, wn * wn]).astype(complex)
    return ContinuousModel((k * wn * wn,), (1.0, 2 * zeta * wn, wn * wn), tuple(complex(p) for p in poles))
