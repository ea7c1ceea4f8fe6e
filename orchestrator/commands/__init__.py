"""The ``orchestrate`` commands, one module each, and what every command module uses.

A command module (``orchestrator/commands/NAME.py``) has

- ``NAME``: the command as typed (``"vss-check"``), ``HELP``: its one-line help, and ``ORDER``:
  where ``orchestrate --help`` lists it;
- ``add_arguments(parser)``: its options, on the :class:`argparse.ArgumentParser` the command line
  made for it;
- ``run(args) -> int``: check the options (every problem at once, as a
  :class:`~orchestrator.core.errors.ScenarioError`), do the work, print what a person reads, and
  return the exit code.

:mod:`orchestrator.cli` finds the modules here, so adding a command is one new file. A command
module is thin: it imports what it runs (``orchestrator.analyses``, ``orchestrator.exports``,
``orchestrator.core``) inside ``run``, so that ``orchestrate --help`` and a wrong option answer
at once.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_SIMULATION = 1
"""Exit code when the simulation failed."""
EXIT_SCENARIO = 2
"""Exit code when the scenario or the command line is wrong."""


def say(message: str) -> None:
    """Tell the person at the terminal (on stderr, so that stdout stays the result)."""
    print(message, file=sys.stderr)


def warn(warnings) -> None:
    """Say each of ``warnings`` as a warning."""
    for warning in warnings:
        say(f"warning: {warning}")


def progress(what: str = "simulating", unit: str = "s"):
    """A progress bar on a terminal for work longer than a few seconds (:mod:`orchestrator.core.progress`)."""
    from ..core.progress import Progress

    return Progress(what, unit)


class Claimed:
    """The result folder of the running command and how far it got, for the message when it is
    interrupted (:func:`orchestrator.cli.main` reads and clears it)."""

    folder = None
    done = ""


def claim(out: Path, command: str):
    """Claim the result folder ``out`` for ``command`` (:func:`orchestrator.core.output.claim`)."""
    from ..core.output import claim as claim_folder

    Claimed.folder = claim_folder(out, command)
    return Claimed.folder


def commit(folder, out: Path) -> Path:
    """Put the claimed result in place; the folder as the user wrote it (or where it went instead)."""
    done = folder.commit()
    if done != folder.target:
        say(f"warning: {out} changed while the command ran (files this tool did not write appeared there); "
            f"the results went to {done} instead")
        return done
    return out


def out_folder(args, suffix: str = "") -> Path:
    """``--out``, else ``results/<scenario name><suffix>``."""
    return args.out if args.out is not None else Path("results") / f"{args.scenario.stem}{suffix}"


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The options of every command that reads a scenario: the file, ``--set`` and ``--fmu-dir``."""
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="INSTANCE.PARAM=VALUE",
                   help="override a parameter, with a unit if you like: --set line_a.length='100 in'")
    add_fmu_dir(p)


def add_output_file(p: argparse.ArgumentParser, metavar: str, what: str) -> None:
    """``-o/--output FILE``, required: the file an export writes."""
    p.add_argument("-o", "--output", dest="output", type=Path, required=True, metavar=metavar, help=what)


def load_system(args):
    """The command line's scenario resolved: ``SCENARIO`` with ``--set``, FMUs from ``--fmu-dir``
    (built first if stale)."""
    from ..core import runner

    return runner.load(args.scenario, args.overrides, args.fmu_dir, say=say)


def export(args, exporter) -> int:
    """Write the command line's system with ``exporter`` (``export_ssp``, ``export_fmu``) to
    ``--output``, and say what was written."""
    done = exporter(load_system(args), args.output, say=say)
    print(f"{args.scenario}: {done.summary()}")
    return 0


def add_fmu_dir(p: argparse.ArgumentParser, built: bool = True) -> None:
    """``--fmu-dir``."""
    p.add_argument("--fmu-dir", type=Path, default=None,
                   help="folder of FMUs (default: build/fmus" + (", built on demand)" if built else ")"))


def add_backend(p: argparse.ArgumentParser, shown: bool = False) -> None:
    """``--backend fmu|in-process`` (hidden but for ``run``)."""
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu",
                   help="run the FMUs (default) or the same models in-process, for comparison" if shown
                   else argparse.SUPPRESS)


def add_workers(p: argparse.ArgumentParser, default: int | None, help_workers: str, help_scheduler: str) -> None:
    """``--workers N`` or ``--scheduler ADDRESS``, not both."""
    workers = p.add_mutually_exclusive_group()
    workers.add_argument("--workers", type=int, default=default, help=help_workers)
    workers.add_argument("--scheduler", default=None, help=help_scheduler)


def option_value(args, option: str):
    """The value of ``--some-option`` in ``args``."""
    return getattr(args, option.lstrip("-").replace("-", "_"))


def quantities(args, options: dict[str, str]) -> dict:
    """Command-line values with units (``--fmax '500 Hz'``) in SI, every problem at once.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.
    options : dict of str to str
        Each option (``"--fmax"``) and the SI unit of its value (``"s"``, ``"Hz"``, ``"A"``, ``"m"``).

    Returns
    -------
    dict
        Each option's value in SI, None where the option was not given.

    Raises
    ------
    ScenarioError
        Listing every value that is not a quantity of its unit.
    """
    from ..core.errors import Location, Problem, ScenarioError
    from ..core.units import Unit, UnitProblem, to_si

    units = {"s": Unit("s", (("s", 1),)), "Hz": Unit("Hz", (("s", -1),)), "A": Unit("A", (("A", 1),)),
             "m": Unit("m", (("m", 1),))}
    values, problems = {}, []
    for option, unit in options.items():
        raw = option_value(args, option)
        if raw is None:
            values[option] = None
            continue
        try:
            values[option] = to_si(raw, units[unit])
        except UnitProblem as e:
            problems.append(Problem(Location(option, None, str(raw)), str(e)))
    if problems:
        raise ScenarioError(problems)
    return values


def problem(option: str, value, message: str):
    """A :class:`~orchestrator.core.errors.Problem` with an option's value."""
    from ..core.errors import Location, Problem

    return Problem(Location(option, None, str(value)), message)


def refuse(problems: list) -> None:
    """Raise a :class:`~orchestrator.core.errors.ScenarioError` of ``problems`` if there are any."""
    if problems:
        from ..core.errors import ScenarioError

        raise ScenarioError(problems)


def workers_problems(args) -> list:
    """Problems of ``--workers`` or ``--scheduler``, for a command that runs on Dask: the number of
    local workers against what this machine holds (:func:`~orchestrator.core.parallel.workers_problem`),
    or the scheduler's address, its form first, then whether a Dask scheduler greets there within
    the connection timeout (:func:`~orchestrator.core.parallel.scheduler_problem`)."""
    from ..core import parallel

    if args.scheduler is not None:
        message = parallel.scheduler_problem(args.scheduler)
        return [problem("--scheduler", args.scheduler, message)] if message else []
    message = parallel.workers_problem(args.workers) if args.workers is not None else None
    return [problem("--workers", args.workers, message)] if message else []
