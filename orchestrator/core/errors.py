"""The two kinds of error the orchestrator reports (CONVENTIONS 6).

- :class:`ScenarioError`: something wrong with the scenario or the command line, found before
  the run; it lists every problem at once, each with file, line, key path and what is wrong.
  The CLI prints it without a traceback and exits with code 2.
- :class:`SimulationError`: a run that failed: which instance, at what time, and the FMU's log.
  The CLI exits with code 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """Where in the input something is: ``pulse_test.yaml:14 connections[2]``.

    Attributes
    ----------
    source : str
        The file name as given, or ``--set``.
    line : int or None
        The line in ``source`` (1-based), ``None`` where there is none (a mapping built in Python).
    path : str
        The key path, e.g. ``components.line_a.parameters.length`` (may be empty).
    """

    source: str
    """File name as given, or ``--set``."""
    line: int | None
    path: str
    """Key path, e.g. ``components.line_a.parameters.length``."""

    def __str__(self) -> str:
        where = f"{self.source}:{self.line}" if self.line is not None else self.source
        return _printable(f"{where} {self.path}" if self.path else where)


def _printable(text: str) -> str:
    """``text`` with its control characters escaped (``\\n``), so that a location stays on its line."""
    return "".join(c if c.isprintable() or c == " " else c.encode("unicode_escape").decode("ascii") for c in text)


@dataclass(frozen=True)
class Problem:
    """One problem found in the input, printed as ``where: message``.

    Attributes
    ----------
    where : Location
        Where it was written.
    message : str
        What is wrong, and where possible the valid choices.
    """

    where: Location
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.message}"


class ScenarioError(Exception):
    """Every problem found in a scenario (or the command line), all at once.

    The CLI prints it without a traceback and exits with code 2.

    Parameters
    ----------
    problems : list of Problem
        Every problem found; the message is one line per problem.

    Attributes
    ----------
    problems : list of Problem
    """

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class SimulationError(Exception):
    """A run that could not go on: the instance, the time, what the FMU said.

    The CLI exits with code 1.

    Parameters
    ----------
    instance : str
        The instance's name in the scenario (or the column's instance, for a non-finite value).
    time : float or None
        The simulated time [s] at which it failed; ``None`` outside the stepping (instantiation).
    message : str
        What went wrong.
    log : list of str or tuple of str, optional
        The FMU's log lines, quoted below the message.

    Attributes
    ----------
    instance : str
    time : float or None
    message : str
    log : list of str
    """

    def __init__(self, instance: str, time: float | None, message: str, log: list[str] | tuple[str, ...] = ()):
        self.instance = instance
        self.time = time
        self.message = message
        self.log = list(log)
        when = f" at t = {time:.9g} s" if time is not None else ""
        text = f"{instance}{when}: {message}"
        if self.log:
            text += "\n" + "\n".join(f"  FMU log: {line}" for line in self.log)
        super().__init__(text)


class InitializationFailed(Exception):
    """An instance refused to initialise (between a backend and the master).

    The master turns it into a :class:`ScenarioError` at the parameter's place in the scenario.

    Parameters
    ----------
    problems : list of tuple of (str or None, str)
        ``(parameter name or None, message)`` for each reason the instance gave.

    Attributes
    ----------
    problems : list of tuple of (str or None, str)
    """

    def __init__(self, problems: list[tuple[str | None, str]]):
        self.problems = list(problems)
        super().__init__("; ".join(m for _, m in self.problems))


def at_most(x: float) -> str:
    """``x`` rounded down to three significant digits, for a message's bound "at most" that holds."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return f"{math.floor(x / scale) * scale:.3g}"


def at_least(x: float) -> str:
    """``x`` rounded up to three significant digits, for a message's bound "at least" that holds."""
    scale = 10.0 ** (math.floor(math.log10(x)) - 2)
    return f"{math.ceil(x / scale) * scale:.3g}"
