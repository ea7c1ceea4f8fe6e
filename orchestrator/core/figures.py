"""What the figures share beyond :func:`~orchestrator.core.results.pyplot` and
:func:`~orchestrator.core.results.display`: how a trace is drawn so that none hides another.

- :func:`time_axis`: time in ms up to a second, else in s.
- :func:`active_window`: where the signals change, found from the data: ``plot.png`` shows it in a
  second column when it is much shorter than the run (a pulse test's first 100 ms of a second).
- :func:`chattering`: a trace that keeps reversing to the end of the run (a VSS controller's
  current) is drawn as its running band, minimum to maximum, with its mean where it chatters
  (:func:`band`), beneath the others.
- :func:`line_style`: colour, dash, width and z-order of the ``k``-th trace of an axes; no two alike.
- :func:`legend_above`: each legend inside its axes, across its top, the y limits raised so that
  no data lies under it.
- :class:`PlotWorker`: a second Python that imports matplotlib (about a third of a second) while
  ``orchestrate run`` sets up and steps, and then draws its ``plot.png``, when a core is free.

Plain functions of arrays and matplotlib objects (matplotlib itself is imported by ``pyplot()``).
"""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
from collections import namedtuple
from pathlib import Path

import numpy as np

DPI = 110
"""The figures' resolution [dots per inch]: they are laid out at it, so what is measured is what is saved."""
CHANGE_FRACTION = 0.02
"""A signal has settled once it stays within this fraction of its range of its final trend."""
TAIL_FRACTION = 0.2
"""The last fifth of the run: a signal's final trend (a line fitted there) and its chattering."""
CHATTER_VARIATION = 5.0
"""A trace chatters when its total variation over the tail exceeds this many times its range
(the shipped runs: 1.8 at most for a ringing or stepping one, 10 and more for a VSS current)."""
DETAIL_SHARE = 0.5
"""``plot.png`` shows the window where the signals change only when it is at most this share of the run."""
DETAIL_ROWS = 40
"""The fewest plotted rows a detail shows (the window is widened to them: an envelope's buckets)."""
BAND_REVERSALS = 6
"""Reversals in the running window of a chattering trace's band and mean (three periods)."""
STYLES = (("-", 1.8), ("--", 1.5), ("-.", 1.3), (":", 1.9), ((0, (7, 2, 1, 2, 1, 2)), 1.2), ((0, (2, 1)), 1.0))
"""Dash and width [pt] of the traces of one axes, in turn, each drawn above the one before (the
later ones mostly thinner; a dotted line a little wider, to stay visible)."""


def time_axis(span: float) -> tuple[float, str]:
    """The factor to and name of the time unit of an axis ``span`` seconds long.

    Parameters
    ----------
    span : float
        The axis's time span [s].

    Returns
    -------
    factor : float
        ``1e3`` for ms up to a second (1 % over it too: a run ends at ``n * h``), else ``1.0``.
    unit : str
        ``"ms"`` or ``"s"``.
    """
    return (1e3, "ms") if span <= 1.01 else (1.0, "s")


def _varies(y: np.ndarray) -> bool:
    spread = float(np.ptp(y)) if len(y) else 0.0
    return spread > 1e-9 * max(float(np.max(np.abs(y))), 1e-300)


def chattering(y: np.ndarray) -> bool:
    """Whether a trace keeps reversing to the end of the run at an amplitude near its range.

    Parameters
    ----------
    y : numpy.ndarray
        The trace, sampled uniformly (or an envelope's minimum/maximum pairs).

    Returns
    -------
    bool
        Its total variation over the last :data:`TAIL_FRACTION` of the rows exceeds
        :data:`CHATTER_VARIATION` times its range (a constant trace never chatters).
    """
    if len(y) < 10 or not _varies(y):
        return False
    tail = y[int(len(y) * (1 - TAIL_FRACTION)):]
    return float(np.sum(np.abs(np.diff(tail)))) > CHATTER_VARIATION * float(np.ptp(y))


def _changes(t: np.ndarray, y: np.ndarray) -> tuple[float, float] | None:
    """When ``y`` first leaves its start and when it last leaves its final trend, or None."""
    tol = CHANGE_FRACTION * float(np.ptp(y))
    moved = np.nonzero(np.abs(y - y[0]) > tol)[0]
    if not len(moved):
        return None
    tail = slice(int(len(t) * (1 - TAIL_FRACTION)), None)
    slope, offset = np.polyfit(t[tail] - t[0], y[tail], 1) if len(t[tail]) > 1 else (0.0, y[-1])
    off = np.nonzero(np.abs(y - (offset + slope * (t - t[0]))) > tol)[0]
    return float(t[max(moved[0] - 1, 0)]), float(t[off[-1]] if len(off) else t[moved[0]])


def active_window(t: np.ndarray, data: np.ndarray) -> tuple[float, float] | None:
    """Where the signals change: from the first leaving its start value to the last settling on
    its final trend (a line fitted to the last :data:`TAIL_FRACTION`: a ramping position settles
    too), padded a little and widened to :data:`DETAIL_ROWS` rows.

    Parameters
    ----------
    t : numpy.ndarray
        Time [s], increasing.
    data : numpy.ndarray
        One column per signal, a row per time (an envelope's rows too).

    Returns
    -------
    tuple of float or None
        ``(start, end)`` [s]; None when it would be over :data:`DETAIL_SHARE` of the run, when
        nothing changes, or when most of the changing signals chatter (:func:`chattering`; those
        are left out of the window otherwise).
    """
    if len(t) < 2 * DETAIL_ROWS:
        return None
    varying = [y for y in np.asarray(data, dtype=float).T if _varies(y)]
    calm = [y for y in varying if not chattering(y)]
    spans = [s for s in (_changes(t, y) for y in calm) if s is not None]
    if not spans or len(calm) < 0.5 * len(varying):
        return None
    start, end = min(s[0] for s in spans), max(s[1] for s in spans)
    pad = max(end - start, t[1] - t[0])
    first = int(np.searchsorted(t, max(t[0], start - 0.05 * pad)))
    last = int(np.searchsorted(t, end + 0.1 * pad))
    last = min(max(last, first + DETAIL_ROWS), len(t) - 1)
    lo, hi = float(t[first]), float(t[last])
    return (lo, hi) if hi - lo <= DETAIL_SHARE * (t[-1] - t[0]) else None


def band(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A chattering trace as its running minimum, maximum and mean where it chatters, and as
    itself elsewhere (before a sliding mode is reached).

    The running window holds :data:`BAND_REVERSALS` of the trace's longer spacings of reversals
    (the 90th percentile: a chattering current's small wiggles between its switchings do not
    shorten it); the trace chatters where a window holds half as many reversals or more, gaps
    shorter than two windows closed.

    Parameters
    ----------
    y : numpy.ndarray
        The trace (any unit), sampled uniformly.

    Returns
    -------
    low, high, mean : numpy.ndarray
        Per sample, as ``y``: the window's minimum, maximum and mean where it chatters, else ``y``.
    chatters : numpy.ndarray of bool
        Where it chatters.
    """
    from scipy.ndimage import maximum_filter1d, minimum_filter1d, uniform_filter1d

    y = np.asarray(y, dtype=float)
    step = np.sign(np.diff(y))
    last = np.maximum.accumulate(np.where(step != 0, np.arange(len(step)), 0))  # a flat step keeps its sign
    held = step[last]
    reversal = np.zeros(len(y))
    reversal[1:-1] = (held[1:] != held[:-1]) & (held[:-1] != 0)
    at = np.nonzero(reversal)[0]
    if len(at) < BAND_REVERSALS:
        return y, y, y, np.zeros(len(y), dtype=bool)
    window = int(min(max(3, BAND_REVERSALS * np.percentile(np.diff(at), 90)), len(y)))
    chatters = uniform_filter1d(reversal, window, mode="reflect") * window >= BAND_REVERSALS / 2 - 1e-9
    chatters = minimum_filter1d(maximum_filter1d(chatters.astype(np.uint8), 2 * window), 2 * window) > 0
    low = np.where(chatters, minimum_filter1d(y, window, mode="reflect"), y)
    high = np.where(chatters, maximum_filter1d(y, window, mode="reflect"), y)
    return low, high, np.where(chatters, uniform_filter1d(y, window, mode="reflect"), y), chatters


def line_style(k: int, busy: bool = False) -> dict:
    """Keyword arguments of ``Axes.plot`` for the ``k``-th trace of an axes.

    Parameters
    ----------
    k : int
        The trace's place in its axes, from 0.
    busy : bool, optional
        A chattering trace (:func:`chattering`): thin, a little transparent, beneath the others.

    Returns
    -------
    dict
        ``color`` (``C0``...), ``linestyle`` and ``linewidth`` [pt] of :data:`STYLES` in turn,
        ``zorder`` rising with ``k`` (the later, thinner traces on top).
    """
    dash, width = STYLES[k % len(STYLES)]
    style = {"color": f"C{k % 10}", "linestyle": dash, "linewidth": width, "zorder": 3 + 0.01 * k}
    if busy:
        style.update(linestyle="-", linewidth=0.8, alpha=0.6, zorder=1 + 0.01 * k)
    return style


def legend_above(fig, axes, fontsize: float = 7.5) -> None:
    """Give each of ``axes`` that has labelled artists a legend inside it, in rows across its top,
    and raise its y limits so that the data stays below the legend. Call it after the layout.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (its renderer measures the legends).
    axes : iterable of matplotlib.axes.Axes
        The axes to give a legend.
    """
    renderer = fig.canvas.get_renderer()
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        if not handles:
            continue
        width = ax.get_window_extent(renderer).width
        for ncol in range(len(handles), 0, -1):
            legend = ax.legend(handles, labels, loc="upper left", ncol=ncol, fontsize=fontsize, framealpha=0.9,
                               borderaxespad=0.3, columnspacing=1.2, handlelength=2.6)
            if legend.get_window_extent(renderer).width <= width - 8 or ncol == 1:
                break
        share = min(legend.get_window_extent(renderer).height / ax.get_window_extent(renderer).height + 0.03, 0.6)
        low, high = ax.get_ylim()
        ax.set_ylim(low, low + (high - low) / (1.0 - share))


_WORKER = """
import json, os, pickle, signal, sys
for name in ("SIGINT", "SIGHUP", "SIGQUIT"):  # the terminal's signals are the parent's to handle
    signal.signal(getattr(signal, name), signal.SIG_IGN)
sys.path[:] = json.loads(sys.argv[1])
from orchestrator.core import results
results.agg_figure()  # matplotlib imported, while the parent runs
request = sys.stdin.buffer.read()
if request:
    path, record, title = pickle.loads(request)
    from orchestrator.core.figures import Record
    results.plot(path, Record(*record), title)
    sys.stdout.write("drawn")
    sys.stdout.flush()
    os._exit(0)  # the file is written and closed: no tearing matplotlib down while the parent waits
"""


def core_free() -> bool:
    """Whether a core is idle now, besides this process's: fewer tasks runnable than cores (the
    kernel's count in ``/proc/loadavg``, this one among them), else (no such file) a load average
    below the cores but one."""
    cores = os.cpu_count() or 1
    try:
        with open("/proc/loadavg") as f:
            return cores > 1 and int(f.read().split()[3].split("/")[0]) < cores
    except (OSError, ValueError, IndexError):
        return cores > 1 and hasattr(os, "getloadavg") and os.getloadavg()[0] < cores - 1


class Record(namedtuple("Record", "columns units data rows")):
    """What ``plot.png`` is drawn from, of a :class:`~orchestrator.core.master.Result` (a worker's copy)."""

    @property
    def time(self) -> np.ndarray:
        """The time column [s]."""
        return self.data[:, 0]


class PlotWorker:
    """A second Python that draws ``plot.png`` (:func:`orchestrator.core.results.plot`): started
    before the run, it imports matplotlib while the run sets up and steps, then draws the record
    it is sent. Only when a core is free (:func:`core_free`): else, and whenever it fails, the
    caller draws the plot itself.
    """

    TIMEOUT = 300.0
    """[s] The longest it may take to draw, before it is given up (and the plot drawn here)."""

    def __init__(self):
        self._process = None
        if core_free():
            try:
                self._process = subprocess.Popen([sys.executable, "-c", _WORKER, json.dumps(sys.path)],
                                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                                 stderr=subprocess.DEVNULL)
            except OSError:
                self._process = None

    def plot(self, path: Path, result, title: str) -> bool:
        """Have ``plot.png`` drawn at ``path`` from ``result`` (a :class:`~orchestrator.core.master.Result`).

        Returns
        -------
        bool
            Whether it was drawn (False: no worker, or it failed; the caller draws it).
        """
        if self._process is None:
            return False
        record = (result.columns, result.units, result.data, result.rows)
        try:
            out, _ = self._process.communicate(pickle.dumps((str(path), record, title), pickle.HIGHEST_PROTOCOL),
                                               timeout=self.TIMEOUT)
            return self._process.returncode == 0 and out == b"drawn"
        except (OSError, subprocess.TimeoutExpired):
            return False
        finally:
            self.close()

    def close(self) -> None:
        """End the worker (if it runs still); the plot is then drawn, if at all, by the caller."""
        if self._process is not None:
            if self._process.poll() is None:
                self._process.kill()
            self._process.wait()
            self._process = None
