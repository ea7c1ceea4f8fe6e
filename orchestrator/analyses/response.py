"""Figures of a response, shared by the analyses (tune, compare, sweep, line study): the
step-response metrics, the oscillation's frequency and damping, and the ISE (thesis Chapter IV,
Table I, Tables X-XI).

Plain functions of arrays, tested against analytic cases.
"""

from __future__ import annotations

import math

import numpy as np

SETTLING_BAND = 0.02
"""Settling band, as a fraction of the reference change (2 %)."""
DELAY_FRACTION = 0.02
"""The response delay is the time until the output has moved this fraction of the change."""
STEADY_FRACTION = 0.2
"""The steady state is the last fifth of the run (steady error, ripple, chattering index)."""


def reference_start(t: np.ndarray, r: np.ndarray) -> float:
    """When the reference leaves its initial value (its start for a step at ``t[0]``)."""
    moved = np.nonzero(np.abs(r - r[0]) > 1e-9 * max(np.max(np.abs(r)), 1e-300))[0]
    if len(moved) == 0:
        return float(t[0])
    k = moved[0]
    return float(t[k - 1]) if k > 0 else float(t[0])


def metrics(t: np.ndarray, r: np.ndarray, y: np.ndarray, u: np.ndarray | None = None,
            band: float = SETTLING_BAND, steady_fraction: float = STEADY_FRACTION) -> dict:
    """Figures of a response ``y`` to a reference ``r`` (both sampled at ``t``), and of the
    control ``u`` when given:

    - ``delay``: from the start of the reference change until ``y`` has moved
      ``DELAY_FRACTION`` of the change ``r[-1] - y[0]``;
    - ``rise_time``: from 10 % to 90 % of the change (first crossings);
    - ``overshoot``: the largest excursion beyond the final reference, in % of the change;
    - ``settling_time``: from the start of the change until ``y`` stays within ``band`` of the
      final reference (``None`` if it does not by the end of the run);
    - ``steady_error``: mean of ``r - y`` over the last ``steady_fraction`` of the run;
    - ``steady_ripple``: peak-to-peak of ``y`` there, in % of the change (a sustained
      oscillation shows here);
    - ``ise``: the integral of ``(r - y)^2`` over the run (trapezoidal, Figure 11);
    - ``chattering``: total variation of ``u`` per second over the steady state [unit of u / s];
    - ``first_peak_time`` and ``first_peak``: the first maximum beyond half the change, its
      value in % of the change (``None`` without one);
    - ``oscillation_hz``: the dominant frequency of the oscillation about the final value
      (:func:`oscillation`; ``None`` with fewer than 3 crossings).

    Times are in s, relative to the start of the reference change.
    """
    t, r, y = (np.asarray(a, dtype=float) for a in (t, r, y))
    change = r[-1] - y[0]
    if change == 0:
        raise ValueError("the reference does not differ from the initial output: no response to measure")
    t0 = reference_start(t, r)
    z = (y - y[0]) / change

    def first(condition) -> float | None:
        idx = np.nonzero(condition & (t >= t0))[0]
        return float(t[idx[0]] - t0) if len(idx) else None

    t10, t90 = first(z >= 0.1), first(z >= 0.9)
    settling = _settling_time(t, y, r[-1], band * abs(change), t0)
    steady = t >= t[-1] - steady_fraction * (t[-1] - t[0])
    e = r - y
    out = {
        "delay": first(z >= DELAY_FRACTION),
        "rise_time": (t90 - t10) if t10 is not None and t90 is not None else None,
        "overshoot": float(max(0.0, np.max(z) - 1.0) * 100.0),
        "settling_time": settling,
        "steady_error": float(np.mean(e[steady])),
        "steady_ripple": float((np.max(y[steady]) - np.min(y[steady])) / abs(change) * 100.0),
        "ise": ise(t, r, y),
    }
    if u is not None:
        u = np.asarray(u, dtype=float)
        span = t[steady][-1] - t[steady][0]
        out["chattering"] = float(np.sum(np.abs(np.diff(u[steady]))) / span) if span > 0 else 0.0
    peaks = np.nonzero((z[1:-1] >= z[:-2]) & (z[1:-1] > z[2:]) & (z[1:-1] > 0.5) & (t[1:-1] >= t0))[0] + 1
    out["first_peak_time"] = float(t[peaks[0]] - t0) if len(peaks) else None
    out["first_peak"] = float(z[peaks[0]] * 100.0) if len(peaks) else None
    out["oscillation_hz"] = oscillation(t[t >= t0], y[t >= t0])[0]
    return out


def _settling_time(t: np.ndarray, y: np.ndarray, final: float, tolerance: float, t0: float) -> float | None:
    """From ``t0`` until ``y`` stays within ``tolerance`` of ``final``; None if it does not by the end."""
    outside = np.nonzero(np.abs(y - final) > tolerance)[0]
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1] - t0)


def oscillation(t: np.ndarray, y: np.ndarray) -> tuple[float | None, float | None]:
    """Frequency [Hz] and damping ratio of the oscillation of ``y`` about its final value (the
    mean of its last fifth): the frequency of its spectrum's peak, the damping from the
    logarithmic decrement of the largest excursion in each of the first three
    periods after the first crossing, ``delta = ln(m0/m3)/3``, ``zeta = delta/sqrt(4 pi^2 + delta^2)``."""
    final = float(np.mean(y[t >= t[-1] - 0.2 * (t[-1] - t[0])]))
    z = y - final
    s = np.sign(z)
    crossings = t[1:][s[1:] * s[:-1] < 0]
    if len(crossings) < 3:
        return None, None
    # the dominant frequency: the peak of the spectrum (zero-padded 16 times) of the record,
    # resampled uniformly; zero crossings alone would count the ripple of higher modes
    dt = float(np.min(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    values = np.interp(grid, t, z)
    spectrum = np.abs(np.fft.rfft(values, n=16 * len(values)))
    freqs = np.fft.rfftfreq(16 * len(values), dt)
    spectrum[freqs < 1.0 / (t[-1] - t[0])] = 0.0
    freq = float(freqs[np.argmax(spectrum)])
    period = 1.0 / freq
    maxima = []
    for k in range(4):
        window = (t >= crossings[0] + k * period) & (t < crossings[0] + (k + 1) * period)
        if not np.any(window):
            break
        maxima.append(float(np.max(np.abs(z[window]))))
    zeta = None
    if len(maxima) == 4 and maxima[3] > 0:
        delta = math.log(maxima[0] / maxima[3]) / 3
        zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    return float(freq), zeta


def ise(t: np.ndarray, r: np.ndarray, y: np.ndarray) -> float:
    """The integral of the squared error ``(r - y)^2`` over ``t`` (trapezoidal rule)."""
    e2 = (np.asarray(r, dtype=float) - np.asarray(y, dtype=float)) ** 2
    return float(np.sum(0.5 * (e2[1:] + e2[:-1]) * np.diff(t)))


__all__ = ["DELAY_FRACTION", "SETTLING_BAND", "STEADY_FRACTION", "ise", "metrics", "oscillation",
           "reference_start"]
