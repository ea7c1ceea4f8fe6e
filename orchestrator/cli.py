"""``orchestrate``: the command line, a loop over the command modules in :mod:`orchestrator.commands`.

    orchestrate run SCENARIO [--out DIR] [--set INSTANCE.PARAM=VALUE | KEY=VALUE ...]
    orchestrate identify SCENARIO [--input valve.i --output cylinder.v] [--out DIR] [--set ...]
    orchestrate sweep SCENARIO --grid INSTANCE.PARAM[,...]=V1,V2,... [--workers N | --scheduler ADDRESS]
    orchestrate tune SCENARIO --method powell|ziegler-nichols [--out DIR] [--set ...]
    orchestrate compare FILE [--out DIR]
    orchestrate vss-check SCENARIO --model identified.json | --plant NUM/DEN [--out DIR]
    orchestrate line-study [--length 200 in ...] [--out DIR]
    orchestrate export-ssp SCENARIO -o FILE.ssp [--set ...]
    orchestrate export-fmu SCENARIO -o FILE.fmu [--set ...]
    orchestrate validate SCENARIO [--set ...]
    orchestrate list

Exit codes: 0 success, 1 the simulation failed, 2 the scenario or the command line is wrong
(every problem is listed, with file, line and key; no traceback), 130 / 143 interrupted by
SIGINT / SIGTERM (SIGHUP and SIGQUIT alike: 129, 131; no results written; an earlier result in the same
place is kept).

Every command that writes a result folder claims it first (:mod:`orchestrator.core.output`): a
new or empty folder, or an earlier result of this tool; never a file, never a folder holding
other files; checked before anything runs.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from . import commands
from .commands import EXIT_SCENARIO, EXIT_SIMULATION, Claimed, say


def command_modules() -> list:
    """The command modules of :mod:`orchestrator.commands`, in the order ``--help`` lists them."""
    found = [importlib.import_module(f"{commands.__name__}.{info.name}")
             for info in pkgutil.iter_modules(commands.__path__) if not info.name.startswith("_")]
    return sorted((m for m in found if hasattr(m, "NAME")), key=lambda m: m.ORDER)


def parser() -> argparse.ArgumentParser:
    """The command line: a subcommand per command module, which adds its own options."""
    top = argparse.ArgumentParser(prog="orchestrate", description="Co-simulate servovalve, line and cylinder FMUs.")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in command_modules():
        p = sub.add_parser(module.NAME, help=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    from .core import interrupt
    from .core.errors import ScenarioError, SimulationError
    from .core.output import remove_stale_temporary

    interrupt.install()
    Claimed.folder, Claimed.done = None, ""
    try:
        remove_stale_temporary()
        return args.run(args)
    except ScenarioError as e:
        say(f"error: the scenario has {len(e.problems)} problem{'s' if len(e.problems) != 1 else ''}:")
        for problem in e.problems:
            say(f"  {problem}")
        return EXIT_SCENARIO
    except SimulationError as e:
        if interrupt.state.pending is not None:  # a signal an FMU saw before the master did
            return _interrupted(interrupt.Interrupted(interrupt.state.pending, e.time))
        say(f"error: the simulation failed: {e}")
        return EXIT_SIMULATION
    except interrupt.Interrupted as e:
        return _interrupted(e)
    except KeyboardInterrupt:  # before the handler was installed
        return _interrupted(interrupt.Interrupted(2))
    except BrokenPipeError:  # output piped into e.g. head
        sys.stderr.close()
        return 0
    finally:
        folder, Claimed.folder = Claimed.folder, None
        if folder is not None and folder.committed is None:
            folder.discard()
        interrupt.uninstall()


def _interrupted(e) -> int:
    """Say what an interrupted command left, and exit with 128 + the signal."""
    folder = Claimed.folder
    if folder is not None and folder.committed is None:
        folder.discard()
        kept = "; no results written" + (f"; {folder.target} is unchanged" if folder.target.exists()
                                         else f"; {folder.target} was not created")
    elif folder is not None:  # a command that keeps what it had (calibrate's last complete iterate)
        kept = f"; the last complete result is in {folder.committed}"
    else:
        kept = "; no results written"
    done = f" with {Claimed.done}" if Claimed.done else ""
    say(f"interrupted ({e}){e.where()}{done}{kept}")
    return e.exit_code


if __name__ == "__main__":
    sys.exit(main())
