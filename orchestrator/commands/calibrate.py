"""``orchestrate calibrate CALIBRATION.yaml``: fit a scenario's physical parameters to measured
records (:mod:`orchestrator.analyses.calibration`, :mod:`~orchestrator.analyses.calibration_fit`,
written out by :mod:`~orchestrator.analyses.calibration_report`)."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

from . import Claimed, add_backend, add_fmu_dir, add_workers, claim, commit, problem, refuse, say, workers_problems

NAME = "calibrate"
HELP = "fit physical parameters to measured records (least squares on the co-simulation), with standard errors"
ORDER = 45


def add_arguments(p) -> None:
    p.add_argument("calibration", type=Path, help="calibration YAML file: the cases, their records, the parameters")
    p.add_argument("--max-evaluations", type=int, default=50,
                   help="at most this many evaluations of every case, the Jacobians' runs not counted (default 50)")
    add_workers(p, 1, "run the Jacobian's columns and the cases on this many local Dask workers (default 1: in "
                      "this process)", "... or on the Dask cluster at this address")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<calibration name>)")
    add_fmu_dir(p)
    add_backend(p)


def dask_batch(args, stack, setup):
    """The fit's batch on Dask workers (``--workers N > 1`` or ``--scheduler``), else None."""
    if not (args.workers > 1 or args.scheduler):
        return None
    from ..analyses.calibration_fit import tasks_of
    from ..core.parallel import dask_client

    client = stack.enter_context(dask_client(args.workers, args.scheduler))
    tasks = client.scatter(tasks_of(setup, args.backend), broadcast=True)  # the systems sent once

    def batch(runs):  # a task per run, which the scheduler gives to the next free worker (the cases' costs differ)
        return client.gather(client.map(_apply, [tasks] * len(runs), runs, pure=False))

    say(f"  the runs on {len(client.scheduler_info()['workers'])} Dask workers")
    return batch


def _apply(tasks, run):
    case, values = run
    return tasks[case](values)


def run(args) -> int:
    from ..analyses import calibration, calibration_fit, calibration_report
    from ..core.interrupt import Interrupted

    problems = workers_problems(args)
    if args.max_evaluations < 1:
        problems.append(problem("--max-evaluations", args.max_evaluations, "must be >= 1"))
    refuse(problems)
    setup = calibration_fit.resolve(calibration.load(args.calibration), args.fmu_dir, say=say)
    out = args.out if args.out is not None else Path("results") / args.calibration.stem
    folder = claim(out, "calibrate")
    names = [f.target for f in setup.free]
    say(f"{args.calibration}: {len(setup.systems)} cases, {len(setup.targets)} outputs compared, fitting "
        f"{', '.join(names)}")
    shown = {"evaluations": 0}

    def progress(kind, ev):
        if kind == "evaluation":
            shown["evaluations"] += 1
            nrmse = ", ".join(f"{c} {100 * e:.3g} %" for (c, _), e in ev.nrmse.items())
            say(f"  {shown['evaluations']:3d}  cost {ev.cost:.6g}  NRMSE {nrmse}  "
                + "  ".join(f"{n} {ev.values[n]:.6g}" for n in names)
                + "".join(f"  ({case} failed: {e[:120]})" for case, e in ev.errors.items()))
            Claimed.done = f"{shown['evaluations']} evaluations done"

    with contextlib.ExitStack() as stack:
        batch = dask_batch(args, stack, setup) or calibration_fit.local_batch(setup, args.backend)
        start = time.perf_counter()  # the fit's time, without the cluster's start
        try:
            fit = calibration_fit.fit(setup, batch, args.max_evaluations, progress)
        except Interrupted as e:
            if getattr(e, "fit", None) is not None:  # the last complete iterate, kept
                calibration_report.write(folder.path, e.fit, time.perf_counter() - start, args.backend)
                commit(folder, out)
            raise
    data = calibration_report.write(folder.path, fit, time.perf_counter() - start, args.backend)
    out = commit(folder, out)
    report(data)
    print(f"results: {out}/ (calibration.json, parameters.csv, history.csv, fit.png, correlation.png, "
          f"<case>/scenario.yaml and fit.csv)")
    return 0


def report(data: dict) -> None:
    """Print the fitted values, each output's fit and the verdict."""
    from ..core.results import display

    print(f"{data['calibration']}: {data['status']} after {data['evaluations']} evaluations ({data['runs']} runs, "
          f"{data['wall_time']:.1f} s): {data['message']}")
    for p in data["parameters"]:
        unit, scale = display(p["unit"])
        error = f" +- {p['standard_error'] * scale:.3g}" if p["standard_error"] is not None else " (undetermined)"
        print(f"  {p['name']} = {p['value'] * scale:.6g}{error} {unit}" + ("  (at a bound)" if p["at_bound"] else ""))
    for o in data["outputs"]:
        unit, scale = display(o["unit"])
        nrmse = f"{100 * o['nrmse']:.3g} %" if o["nrmse"] is not None else "failed"
        largest = f"{o['largest_error'] * scale:.4g} {unit}" if o["largest_error"] is not None else "-"
        print(f"  {o['case']}: {o['output']} NRMSE {nrmse}, largest error {largest}")
        for name, m in (o["second_order"] or {}).items():
            print(f"    second-order model of the {name} response: damping {m['damping_ratio']:.3g}, natural "
                  f"frequency {m['natural_frequency_hz']:.3g} Hz")
    if data["reasons"]:
        print(f"POOR FIT (the goal: NRMSE at most {100 * data['goal_nrmse']:g} %): " + "; ".join(data["reasons"]))
    else:
        print(f"good fit: every NRMSE at most {100 * data['goal_nrmse']:g} %")
