"""SIGINT, SIGTERM, SIGHUP and SIGQUIT: end a command cleanly, between two FMU calls, never inside one.

All four are handled alike (SIGHUP: the terminal closed; SIGQUIT: Ctrl-\\): the command stops,
removes what it wrote, says so, and exits with 128 + the signal (130, 143, 129, 131).

Python delivers a signal by running its handler in the main thread at the next bytecode, which
may be inside an FMU's Python code (pythonfmu's slaves run in this interpreter): an exception
raised there turns into ``fmi2Fatal`` and the run fails blaming the FMU. So :func:`install`
sets a handler that only *notes* a signal while the master talks to the FMUs (inside
:func:`shielded`), and the master calls :func:`check` between steps; outside such a section the
handler raises :class:`Interrupted` at once. The first signal raises; signals during the
clean-up that follows are noted but do not interrupt it.

:class:`Interrupted` derives from ``BaseException``, like ``KeyboardInterrupt``, so that a
``except Exception`` (a sweep point recorded as failed) does not swallow it.
"""

from __future__ import annotations

import contextlib
import signal
from typing import Iterator

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)


class Interrupted(BaseException):
    """The command was interrupted by a signal.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT``, ``signal.SIGTERM``); the exception's text is its name.
    time : float, optional
        The simulated time reached [s], if a co-simulation was running.
    stop_time : float, optional
        That co-simulation's stop time [s].

    Attributes
    ----------
    signum : int
    time : float or None
    stop_time : float or None
    """

    def __init__(self, signum: int, time: float | None = None, stop_time: float | None = None):
        self.signum = signum
        self.time = time
        self.stop_time = stop_time
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_code(self) -> int:
        """128 + the signal number, as a shell reports a process ended by it (130, 143)."""
        return 128 + self.signum

    def where(self) -> str:
        """Where the co-simulation was, for the message.

        Returns
        -------
        str
            ``" at t = 1.2 s of 3 s"`` (the ``of`` part if the stop time is known), or ``""`` if no
            co-simulation was running.
        """
        if self.time is None:
            return ""
        of = f" of {self.stop_time:.6g} s" if self.stop_time is not None else ""
        return f" at t = {self.time:.6g} s{of}"


class _State:
    pending: int | None = None
    """The first signal received and not yet raised."""
    raised = False
    shield = 0
    installed = False


state = _State()


def _handler(signum, frame) -> None:
    if state.pending is None and not state.raised:
        state.pending = signum
    if state.shield == 0 and not state.raised:
        state.raised = True
        raise Interrupted(state.pending)


def install() -> None:
    """Handle :data:`SIGNALS` as this module says (the CLI calls it once)."""
    state.pending, state.raised, state.shield = None, False, 0
    for s in SIGNALS:
        signal.signal(s, _handler)
    state.installed = True


def uninstall() -> None:
    """Restore the default handlers."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for s in SIGNALS[1:]:
        signal.signal(s, signal.SIG_DFL)
    state.installed = False
    state.pending, state.raised, state.shield = None, False, 0


def check(time: float | None = None, stop_time: float | None = None) -> None:
    """Raise the signal that came while shielded, if one did and it has not been raised yet.

    Parameters
    ----------
    time : float, optional
        The simulated time reached [s], for the message.
    stop_time : float, optional
        The co-simulation's stop time [s].

    Raises
    ------
    Interrupted
        If a signal came (at simulated ``time``, if given).
    """
    if state.pending is not None and not state.raised:
        state.raised = True
        raise Interrupted(state.pending, time, stop_time)


@contextlib.contextmanager
def shielded() -> Iterator[None]:
    """A section in which a signal is only noted (FMU calls); :func:`check` raises it.

    Yields
    ------
    None
        Sections nest; the handler raises at once again only outside the outermost one.
    """
    state.shield += 1
    try:
        yield
    finally:
        state.shield -= 1
