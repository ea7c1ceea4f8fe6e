"""The two kinds of error the orchestrator reports (CONVENTIONS 6).

- :class:`ScenarioError`: something wrong with the scenario or the command line, found before
  the run; it lists every problem at once, each with file, line, key path and what is wrong.
  The CLI prints it without a traceback and exits with code 2.
- :class:`SimulationError`: a run that failed: which instance, at what time, and the FMU's log.
  The CLI exits with code 1.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """Where in the input something is: ``pulse_test.yaml:14 connections[2]``."""

    source: str
    """File name as given, or ``--set``."""
    line: int | None
    path: str
    """Key path, e.g. ``components.line_a.parameters.length``."""

    def __str__(self) -> str:
        where = f"{self.source}:{self.line}" if self.line is not None else self.source
        return f"{where} {self.path}" if self.path else where


@dataclass(frozen=True)
class Problem:
    where: Location
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.message}"


class ScenarioError(Exception):
    """Every problem found in a scenario (or the command line), all at once."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class SimulationError(Exception):
    """A run that could not go on: the instance, the time, what the FMU said."""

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
    """An instance refused to initialise (between a backend and the master); ``problems`` is a
    list of ``(parameter name or None, message)``."""

    def __init__(self, problems: list[tuple[str | None, str]]):
        self.problems = list(problems)
        super().__init__("; ".join(m for _, m in self.problems))
