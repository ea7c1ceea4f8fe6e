"""Progress on a terminal: a bar with the simulated time, the real-time factor and the time left.

:class:`Progress` is the ``progress(done, total)`` callback the master and the sweep take. It
draws with tqdm on standard error, only when that is a terminal and only once the work has taken
longer than :data:`DELAY` seconds, so short runs and piped or logged output stay clean.

    simulating  37%|███████▍            | t = 1332.0/3600 s, 0.52x real time, 1:12:41 left
    sweep        8/30 points |████▊    | 0:01:57 left
"""

from __future__ import annotations

import shutil
import sys
import time

DELAY = 3.0
"""Seconds of work before a bar appears."""


def _clock(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 3600}:{seconds % 3600 // 60:02d}:{seconds % 60:02d}"


def _bar(what: str, stream, refresh: float):
    from tqdm import tqdm

    class Bar(tqdm):
        extra = ""

        @property
        def format_dict(self):
            return {**super().format_dict, "extra": self.extra}

    # A terminal that reports no size (a fresh pseudo-terminal) is taken as 100 x 24: tqdm would
    # otherwise draw nothing (no rows) or an empty bar (no columns).
    size = shutil.get_terminal_size((100, 24))
    return Bar(total=1.0, desc=what, file=stream, bar_format="{desc} {percentage:3.0f}%|{bar}| {extra}",
               leave=True, ncols=size.columns or 100, nrows=size.lines or 24, mininterval=refresh)


class Progress:
    """``progress(done, total)``: ``unit`` ``"s"`` for simulated seconds, else a count of ``unit``.

    Parameters
    ----------
    what : str, optional
        The bar's label (``"simulating"``, ``"sweep"``).
    unit : str, optional
        ``"s"``: ``done`` and ``total`` are simulated seconds, shown with the real-time factor;
        anything else: a count of ``unit`` (``"points"``).
    stream : file, optional
        Where the bar is drawn (default standard error); nothing is drawn unless it is a terminal.
    delay : float, optional
        Seconds of work before the bar appears [s] (default :data:`DELAY`).
    refresh : float, optional
        The least time between two redraws [s].
    """

    def __init__(self, what: str = "simulating", unit: str = "s", stream=None, delay: float = DELAY,
                 refresh: float = 0.5):
        self.what, self.unit = what, unit
        self.stream = stream if stream is not None else sys.stderr
        self.delay, self.refresh = delay, refresh
        self._bar = None
        self._first: tuple[float, float] | None = None
        self._started = time.perf_counter()
        self._enabled = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, done: float, total: float) -> None:
        """Report ``done`` of ``total`` (in ``unit``); the bar closes when ``done`` reaches ``total``."""
        if not self._enabled or total <= 0:
            return
        now = time.perf_counter()
        if self._first is None:
            self._first = (now, done)  # the rate counts from the first report (the work's start)
        if self._bar is None:
            if now - self._started < self.delay or done >= total:
                return
            self._bar = _bar(self.what, self.stream, self.refresh)
        wall = now - self._first[0]
        rate = (done - self._first[1]) / wall if wall > 0 else 0.0
        left = (total - done) / rate if rate > 0 else float("inf")
        left_text = _clock(left) if left != float("inf") else "?"
        if self.unit == "s":
            text = f"t = {done:.4g}/{total:.4g} s, {rate:.3g}x real time, {left_text} left"
        else:
            text = f"{done:.0f}/{total:.0f} {self.unit}, {left_text} left"
        self._bar.extra = text
        self._bar.update(done / total - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        """Close the bar, if one is drawn (it stays on the terminal)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
