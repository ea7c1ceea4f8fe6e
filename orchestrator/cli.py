"""``orchestrate``: the command line.

    orchestrate run SCENARIO [--out DIR] [--set INSTANCE.PARAM=VALUE ...]
    orchestrate validate SCENARIO [--set ...]
    orchestrate list

Exit codes: 0 success, 1 the simulation failed, 2 the scenario or the command line is wrong
(every problem is listed, with file, line and key; no traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_SIMULATION = 1
EXIT_SCENARIO = 2


def _say(message: str) -> None:
    print(message, file=sys.stderr)


def _progress():
    """A one-line progress bar on a terminal, nothing otherwise."""
    if not sys.stderr.isatty():
        return None
    width = 40

    def show(fraction: float) -> None:
        filled = int(round(width * fraction))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f} %")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return show


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", type=Path, help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="INSTANCE.PARAM=VALUE",
                   help="override a parameter, with a unit if you like: --set line_a.length='100 in'")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of FMUs (default: build/fmus, built on demand)")


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="orchestrate", description="Co-simulate servovalve, line and cylinder FMUs.")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="run a scenario and write results.csv, run.json and plot.png")
    _add_common(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>)")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu",
                   help="run the FMUs (default) or the same models in-process, for comparison")

    p = sub.add_parser("validate", help="check a scenario (and its parameters in the FMUs) without running it")
    _add_common(p)

    p = sub.add_parser("list", help="list the components with their ports, signals and parameters")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of FMUs (default: build/fmus)")
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    from .errors import ScenarioError, SimulationError

    try:
        if args.command == "run":
            return _run(args)
        if args.command == "validate":
            return _validate(args)
        return _list(args)
    except ScenarioError as e:
        _say(f"error: the scenario has {len(e.problems)} problem{'s' if len(e.problems) != 1 else ''}:")
        for problem in e.problems:
            _say(f"  {problem}")
        return EXIT_SCENARIO
    except SimulationError as e:
        _say(f"error: the simulation failed: {e}")
        return EXIT_SIMULATION
    except KeyboardInterrupt:
        _say("interrupted; no results written")
        return 130
    except BrokenPipeError:  # output piped into e.g. head
        sys.stderr.close()
        return 0


def _run(args) -> int:
    from . import runner
    from .results import write_run

    from .errors import Location, Problem, ScenarioError

    out = args.out if args.out is not None else Path("results") / args.scenario.stem
    if out.exists() and not out.is_dir():
        raise ScenarioError([Problem(Location("--out", None, str(out)), "exists and is not a folder")])
    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    prepared, result = runner.simulate(system, args.backend, _progress())
    try:
        write_run(out, prepared, result, args.backend)
    except OSError as e:
        _say(f"error: cannot write the results to {out}: {e.strerror or e}")
        return EXIT_SIMULATION
    lines = ", ".join(f"{n}: {s.sections} sections" + (f" (wave speed {100 * s.wave_speed_deviation:+.2f} %)"
                                                       if s.wave_speed_deviation else "")
                      for n, s in prepared.lines.items())
    print(f"{args.scenario}: {result.n_steps} steps of {prepared.step * 1e6:.4g} us to t = {result.time[-1]:.6g} s "
          f"in {result.wall_time:.2f} s ({result.n_steps / result.wall_time:.0f} steps/s)"
          + (f"; {lines}" if lines else ""))
    print(f"results: {out}/results.csv, {out}/run.json, {out}/plot.png")
    return 0


def _validate(args) -> int:
    from . import runner
    from .master import prepare

    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    prepared = prepare(system, runner.backend("fmu"))
    prepared.close()
    print(f"{args.scenario}: valid; {len(system.instances)} components, {len(system.scenario.connections)} "
          f"connections, step {prepared.step * 1e6:.6g} us, {prepared.n_steps} steps to "
          f"t = {system.start_time + prepared.n_steps * prepared.step:.6g} s")
    for name, s in prepared.lines.items():
        print(f"  {name}: {s.sections} sections{' (chosen from the step)' if s.sections_chosen else ''}, "
              f"wave speed deviation {100 * s.wave_speed_deviation:+.3f} %")
    return 0


def _list(args) -> int:
    from . import runner

    cat = runner.catalog(args.fmu_dir, say=_say)
    for name, t in sorted(cat.types.items()):
        print(f"{name}: {t.description}")
        if t.ports:
            print("  ports:   " + ", ".join(f"{p} ({k}-type)" for p, k in t.ports.items()))
        for label, names in (("inputs:  ", t.signal_inputs), ("outputs: ", t.signal_outputs)):
            if names:
                print(f"  {label}" + ", ".join(f"{n} [{t.variables[n].unit.name}]" for n in names))
        print("  parameters:")
        for p in t.parameters:
            v = t.variables[p]
            unit = f" {v.unit.name}" if v.unit is not None and v.unit.name != "1" else ""
            start = f"{v.start!r}" if isinstance(v.start, str) else f"{v.start:g}"
            print(f"    {p} = {start}{unit}: {v.description}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
