"""``orchestrate sweep SCENARIO|SWEEP_FILE``: a scenario over a grid of parameters, in parallel on Dask
(:mod:`orchestrator.analyses.grid_sweep`)."""

from __future__ import annotations

from pathlib import Path

from ..analyses import INPUT, OUTPUT
from . import (EXIT_SIMULATION, Claimed, add_scenario_arguments, add_workers, claim, commit, out_folder, problem,
               progress, refuse, say, workers_problems)

NAME = "sweep"
HELP = "run a scenario over a grid of parameters, in parallel (Dask)"
ORDER = 30


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("--grid", action="append", default=[], metavar="INSTANCE.PARAM[,...]=V1,V2,...",
                   help="an axis of the grid; parameters before '=' take each value together")
    add_workers(p, None, "local worker processes (default: one per core, no more than the memory holds, nor "
                         "than the runs)", "address of a running Dask scheduler, e.g. tcp://host:8786 (connection "
                                           "timeout 5 s)")
    p.add_argument("--max-total-steps", type=float, default=None, metavar="N",
                   help="the most communication steps of all the runs together (default 1e8, about 3.5 h of one core)")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<name>-sweep)")
    p.add_argument("--input", default=None, help=f"input variable for the figures (default: {INPUT})")
    p.add_argument("--output", default=None, help=f"output variable for the figures (default: {OUTPUT})")


def the_sweep(args):
    """The :class:`~orchestrator.analyses.grid_sweep.Sweep` of a sweep file or of a scenario and ``--grid``."""
    import dataclasses

    from ..analyses.grid_sweep import Sweep, load_sweep_file, parse_grid
    from ..core.errors import ScenarioError
    from ..core.schema import read_yaml

    try:
        text, _, _ = read_yaml(args.scenario, "scenario")
    except ScenarioError:
        text = None  # the scenario loader says what is wrong with it
    axes = parse_grid(args.grid)
    if isinstance(text, dict) and "grid" in text:
        sweep = load_sweep_file(args.scenario)
        sweep = dataclasses.replace(sweep, axes=sweep.axes + axes)
    else:
        if not axes:
            refuse([problem("--grid", "", "a sweep of a scenario needs at least one --grid axis (or give a sweep "
                                          "file)")])
        sweep = Sweep(args.scenario.resolve(), axes)
    return dataclasses.replace(sweep, fixed=tuple(args.overrides), input=args.input or sweep.input,
                               output=args.output or sweep.output)


def run(args) -> int:
    import dataclasses
    import math

    from ..analyses.grid_sweep import run_sweep, sweep_problems
    from ..core.errors import ScenarioError

    problems = workers_problems(args)
    if args.max_total_steps is not None and not (math.isfinite(args.max_total_steps) and args.max_total_steps >= 1):
        problems.append(problem("--max-total-steps", args.max_total_steps, "must be a number of steps, at least 1"))
    try:
        sweep = the_sweep(args)
    except ScenarioError as e:
        refuse(e.problems + problems)
    if args.max_total_steps is not None:
        sweep = dataclasses.replace(sweep, max_total_steps=args.max_total_steps)
    refuse(problems + sweep_problems(sweep))
    out = out_folder(args, "-sweep")
    folder = claim(out, "sweep")
    bar = progress("sweep", "points")

    def show(done, total):
        Claimed.done = f"{done} of {total} points done"
        bar(done, total)

    records = run_sweep(sweep, folder.path, args.workers, args.scheduler, args.fmu_dir, show, say=say)
    out = commit(folder, out)
    failed = [r for r in records if r["status"] != "ok"]
    bode = f", Bode plot: {out}/sweep_bode.png" if (Path(out) / "sweep_bode.png").is_file() else ""
    print(f"{args.scenario}: {len(records)} points, {len(records) - len(failed)} ok, {len(failed)} failed; "
          f"table: {out}/sweep.csv, plot: {out}/sweep.png{bode}, runs: {out}/point-NNN/")
    for r in failed:
        print(f"  failed: {' '.join(r['overrides'])}: {r['error']}")
    return EXIT_SIMULATION if failed else 0
