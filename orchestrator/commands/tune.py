"""``orchestrate tune SCENARIO --method powell|ziegler-nichols``: tune a scenario's PID
(:mod:`orchestrator.analyses.control_design`, written out by :mod:`orchestrator.analyses.tune_report`)."""

from __future__ import annotations

import contextlib
from pathlib import Path

from . import (EXIT_SIMULATION, Claimed, add_backend, add_scenario_arguments, add_workers, claim, commit, load_system,
               out_folder, problem, quantities, refuse, say, workers_problems)

NAME = "tune"
HELP = "tune a scenario's PID: Ziegler-Nichols from the open-loop step response, Powell's minimisation of the ISE"
ORDER = 40


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("--method", choices=("powell", "ziegler-nichols"), required=True,
                   help="powell: minimise the ISE over Kp, Ki, Kd (Ziegler-Nichols is computed too, for comparison)")
    p.add_argument("--controller", default=None, help="the PID instance (default: the scenario's only controller)")
    p.add_argument("--step-current", default="5 mA",
                   help="current step of the open-loop (Ziegler-Nichols) response (default: 5 mA)")
    p.add_argument("--start", default=None, metavar="KP,KI,KD",
                   help="Powell's starting gains, with units if you like (default: the scenario's gains, or the "
                        "Ziegler-Nichols PID gains if those are all zero)")
    p.add_argument("--params", default="Kp,Ki,Kd", metavar="GAINS",
                   help="the gains Powell varies, e.g. Kp,Ki for a PI (default: Kp,Ki,Kd; the others keep their start)")
    p.add_argument("--ftol", type=float, default=0.01,
                   help="stop when the ISE changes by less than this fraction (default: 0.01, as the thesis)")
    p.add_argument("--max-evaluations", type=int, default=200, help="at most this many co-simulations (default 200)")
    p.add_argument("--seed-grid", action="store_true",
                   help="first evaluate every combination of 1/3, 1 and 3 times the start of each varied gain, "
                        "and start Powell from the best")
    add_workers(p, 1, "run the independent evaluations (Ziegler-Nichols, the seed grid) on this many local "
                      "Dask workers (default 1: in this process)", "... or on the Dask cluster at this address")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-tune)")
    add_backend(p)


MIN_STEP_CURRENT, MAX_STEP_CURRENT = 1e-6, 1.0
"""[A] the open-loop step of Ziegler-Nichols' reaction curve, in magnitude."""


def options(args) -> tuple[float, tuple[str, ...]]:
    """The step current in SI and the gains to vary, every problem of the options at once."""
    from ..analyses.control_design import GAINS

    q = quantities(args, {"--step-current": "A"})
    problems = []
    if not MIN_STEP_CURRENT <= abs(q["--step-current"] or 0.0) <= MAX_STEP_CURRENT:
        problems.append(problem("--step-current", args.step_current,
                                f"must be from {MIN_STEP_CURRENT * 1e6:g} uA to {MAX_STEP_CURRENT:g} A in magnitude "
                                f"(a servovalve's rated current is some mA)"))
    if not 0 < args.ftol <= 1:
        problems.append(problem("--ftol", args.ftol, "must be a relative tolerance above 0, at most 1"))
    if args.max_evaluations < 1:
        problems.append(problem("--max-evaluations", args.max_evaluations, "must be >= 1"))
    problems += workers_problems(args)
    params = tuple(g.strip() for g in args.params.split(",") if g.strip())
    wrong = [g for g in params if g not in GAINS]
    if wrong or not params:
        problems.append(problem("--params", args.params,
                                f"{', '.join(wrong) or 'nothing'}: the gains to vary are some of Kp, Ki, Kd"))
    refuse(problems)
    return q["--step-current"], params


def start_gains(args, loop, inst) -> dict | None:
    """Powell's start: ``--start``, else the scenario's gains unless all are zero (then None)."""
    from ..analyses.control_design import GAINS
    from ..core.errors import Problem
    from ..core.units import UnitProblem, to_si

    missing = [g for g in GAINS + ("offset",) if g not in inst.parameters]
    if missing:
        refuse([Problem(inst.where, f"{loop.controller} ({inst.type.name}) has no parameter "
                                    f"{', '.join(missing)}: tune tunes a PID (Kp, Ki, Kd, offset)")])
    if args.start is None:
        return {g: float(inst.parameters[g]) for g in GAINS} if any(inst.parameters[g] for g in GAINS) else None
    texts = [s.strip() for s in args.start.split(",")]
    if len(texts) != 3:
        refuse([problem("--start", args.start, "expected three gains KP,KI,KD")])
    start, problems = {}, []
    for g, text in zip(GAINS, texts):
        try:
            start[g] = to_si(text, inst.unit(g))
        except UnitProblem as e:
            problems.append(problem("--start", text, f"{g}: {e}"))
    refuse(problems)
    return start


def dask_batch(args, stack, system, loop):
    """The tuning's ``batch(gain_sets)`` on Dask workers (``--workers N > 1`` or ``--scheduler``), else None."""
    if not (args.workers > 1 or args.scheduler):
        return None
    from ..analyses import control_design as control
    from ..core.parallel import dask_client

    client = stack.enter_context(dask_client(args.workers, args.scheduler))
    task = control.EvaluationTask(system, loop.controller, args.backend)

    def batch(gain_sets):
        return client.gather(client.map(task, gain_sets, pure=False))

    say(f"  independent evaluations on {len(client.scheduler_info()['workers'])} Dask workers")
    return batch


def run(args) -> int:
    from ..analyses import control_design as control, tune_report

    step_current, params = options(args)
    system = load_system(args)
    loop = control.find_loop(system, args.controller)
    inst = system.instances[loop.controller]
    start = start_gains(args, loop, inst)
    found: list = []

    def show(ev):
        ise = ev.figures["ise"]
        say(f"  {len(found) + 1:4d}  " + "  ".join(f"{g} {ev.gains[g]:.6g}" for g in control.GAINS)
            + f"  ISE {ise:.6g}" + ("" if ev.status == "ok" else f"  ({ev.status}: {ev.error})"))
        found.append(ev)
        Claimed.done = f"{len(found)} evaluations done"

    out = out_folder(args, "-tune")
    folder = claim(out, "tune")
    say(f"{args.scenario}: open-loop {step_current * 1e3:g} mA step, Ziegler-Nichols gains, "
        + ("then Powell" if args.method == "powell" else "their ISE"))
    with contextlib.ExitStack() as stack:
        try:
            result = control.tune(system, loop, args.method, step_current, start, args.ftol, args.max_evaluations,
                                  args.backend, progress=show, params=params,
                                  batch=dask_batch(args, stack, system, loop), seed_grid=args.seed_grid)
        except ValueError as e:  # the open-loop response has no reaction curve
            say(f"error: Ziegler-Nichols needs a reaction curve: {e}")
            return EXIT_SIMULATION
    data = tune_report.write_result(folder.path, system, loop, result, args.method, step_current, args.backend)
    out = commit(folder, out)
    report(args, data, inst)
    print(f"results: {out}/ (gains.json, history.csv, reaction.png, tune.png)")
    return 0


def report(args, data: dict, inst) -> None:
    """Print the reaction curve, each method's gains and ISE, and the best."""
    from ..analyses.control_design import GAINS

    units = data["units"]
    rc = data["reaction_curve"]
    print(f"{args.scenario}: reaction curve R_s = {rc['R_s']:.6g} {inst.unit_of('error')}/(s A), "
          f"L_d = {rc['L_d'] * 1e3:.4g} ms")
    rows = [(f"Ziegler-Nichols {k}", b) for k, b in data["ziegler_nichols"].items()]
    if data["powell"]:
        rows += [("Powell start", data["powell"]["start"]), ("Powell best", data["powell"]["best"])]
    for label, b in rows:
        if b is None:
            continue
        ise = f"{b['ise']:.6g}" if b["ise"] is not None else "failed"
        print(f"  {label:<20} " + "  ".join(f"{g} = {b['gains'][g]:.6g} {units[g]}" for g in GAINS)
              + f"  ISE = {ise} {units['ise']}")
    if data["powell"]:
        print(f"  Powell: {data['powell']['evaluations']} evaluations ({data['powell']['message']})")
    if data["best"]:
        print(f"  best: {data['best']['method']}, ISE {data['best']['ise']:.6g}")
