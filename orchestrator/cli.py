"""``orchestrate``: the command line.

    orchestrate run SCENARIO [--out DIR] [--set INSTANCE.PARAM=VALUE | KEY=VALUE ...]
    orchestrate identify SCENARIO [--input valve.i --output cylinder.v] [--out DIR] [--set ...]
    orchestrate sweep SCENARIO --grid INSTANCE.PARAM[,...]=V1,V2,... [--workers N | --scheduler ADDRESS]
    orchestrate tune SCENARIO --method powell|ziegler-nichols [--out DIR] [--set ...]
    orchestrate compare FILE [--out DIR]
    orchestrate vss-check SCENARIO --model identified.json | --plant NUM/DEN [--out DIR]
    orchestrate line-study [--length 200 in ...] [--out DIR]
    orchestrate validate SCENARIO [--set ...]
    orchestrate export-ssp SCENARIO -o FILE.ssp [--set ...]
    orchestrate export-fmu SCENARIO -o FILE.fmu [--set ...]
    orchestrate list

Exit codes: 0 success, 1 the simulation failed, 2 the scenario or the command line is wrong
(every problem is listed, with file, line and key; no traceback), 130 / 143 interrupted by
SIGINT / SIGTERM (no results written; an earlier result in the same place is kept).

Every command that writes a result folder claims it first (:mod:`orchestrator.output`): a new
or empty folder, or an earlier result of this tool; never a file, never a folder holding other
files; checked before anything runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from pathlib import Path

EXIT_SIMULATION = 1
EXIT_SCENARIO = 2


def _say(message: str) -> None:
    print(message, file=sys.stderr)


def _progress(what: str = "simulating", unit: str = "s"):
    """A progress bar on a terminal for work longer than a few seconds (:mod:`orchestrator.progress`)."""
    from .progress import Progress

    return Progress(what, unit)


def _warn(warnings) -> None:
    for warning in warnings:
        _say(f"warning: {warning}")


class _Claimed:
    """The result folder of the running command and how far it got, for the message when it is
    interrupted."""

    folder = None
    done = ""


def _claim(out: Path, command: str):
    from .output import claim

    _Claimed.folder = claim(out, command)
    return _Claimed.folder


def _commit(folder, out: Path) -> Path:
    """Put the claimed result in place; the folder as the user wrote it (or where it went instead)."""
    done = folder.commit()
    if done != folder.target:
        _say(f"warning: {out} changed while the command ran (files this tool did not write appeared there); "
             f"the results went to {done} instead")
        return done
    return out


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

    p = sub.add_parser("identify", help="run a scenario, pulse-test it, estimate a second-order model and "
                                        "compare the linear models")
    _add_common(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-identify)")
    p.add_argument("--input", default="valve.i", help="input variable (default: valve.i)")
    p.add_argument("--output", default="cylinder.v", help="output variable (default: cylinder.v)")
    p.add_argument("--band-db", type=float, default=20.0,
                   help="trust the response where the input's spectrum is within this many dB of its value at "
                        "zero frequency (default: 20)")
    p.add_argument("--fmax", default=None, help="top of the frequency grid, e.g. '500 Hz' (default: 1 kHz)")
    p.add_argument("--estimation-step", default="1 ms", help="sampling step of the estimation (default: 1 ms)")
    p.add_argument("--estimation-start", default="0 s", help="where the estimation data begin (default: 0 s)")
    p.add_argument("--current", default=None,
                   help="operating current of the linear models, e.g. '10 mA' (default: the input's peak)")
    p.add_argument("--initial", default="-2,0.93,0", metavar="A1,A2,B",
                   help="initial estimate of the orthogonal projection, e.g. --initial=-2,0.93,0 (the default; b in SI)")
    p.add_argument("--p0", type=float, default=1e6, help="P(0) = P0 * I for the data scaled to unit peak "
                                                         "(default: 1e6; the thesis: 1)")
    p.add_argument("--exact-projection", action="store_true",
                   help="divide by phi'P phi as the thesis's program does, not 1 + phi'P phi as eq 77-78")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu", help=argparse.SUPPRESS)

    p = sub.add_parser("sweep", help="run a scenario over a grid of parameters, in parallel (Dask)")
    _add_common(p)
    p.add_argument("--grid", action="append", default=[], metavar="INSTANCE.PARAM[,...]=V1,V2,...",
                   help="an axis of the grid; parameters before '=' take each value together")
    workers = p.add_mutually_exclusive_group()
    workers.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    workers.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<name>-sweep)")
    p.add_argument("--input", default=None, help="input variable for the figures (default: valve.i)")
    p.add_argument("--output", default=None, help="output variable for the figures (default: cylinder.v)")

    p = sub.add_parser("tune", help="tune a scenario's PID: Ziegler-Nichols from the open-loop step response, "
                                    "Powell's minimisation of the ISE")
    _add_common(p)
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
    workers = p.add_mutually_exclusive_group()
    workers.add_argument("--workers", type=int, default=1,
                         help="run the independent evaluations (Ziegler-Nichols, the seed grid) on this many local "
                              "Dask workers (default 1: in this process)")
    workers.add_argument("--scheduler", default=None, help="... or on the Dask cluster at this address")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-tune)")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu", help=argparse.SUPPRESS)

    p = sub.add_parser("compare", help="run the cases of a comparison file (open loop, PID, VSS, ...) and plot "
                                       "them together with a table of response metrics")
    p.add_argument("comparison", type=Path, help="comparison YAML file (cases: {NAME: {scenario: FILE}})")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of FMUs (default: build/fmus, built on demand)")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<file name>)")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu", help=argparse.SUPPRESS)

    p = sub.add_parser("vss-check", help="check the existence conditions of a VSS controller's sliding plane "
                                         "(eq 89-90) against a plant model, and plot its phase portrait")
    _add_common(p)
    p.add_argument("--controller", default=None, help="the VSS instance (default: the scenario's only controller)")
    model = p.add_mutually_exclusive_group()
    model.add_argument("--model", type=Path, default=None,
                       help="identified.json from 'orchestrate identify' (its estimated continuous model; "
                            "default: the scenario's 'plant')")
    model.add_argument("--plant", default=None, metavar="NUM/DEN",
                       help="plant from current [A] to the measurement, SI, coefficients highest power first: "
                            "'1.45e6/1,35,4.69e5'")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-vss)")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu", help=argparse.SUPPRESS)

    p = sub.add_parser("line-study", help="the thesis's line study: FDM, MOC (Line FMU, steady and unsteady "
                                          "friction) and the exact laminar line, flow step into an open line")
    p.add_argument("--length", default="200 in", help="line length (default: 200 in, the thesis's)")
    p.add_argument("--diameter", default="0.125 in", help="inner diameter (default: 0.125 in, Appendices B-C)")
    p.add_argument("--sections", type=int, default=16, help="MOC sections (default: 16)")
    p.add_argument("--fdm-sections", type=int, default=4, help="FDM sections (default: 4, the thesis's)")
    p.add_argument("--fdm-step", default="0.5 ms", help="FDM time step (default: 0.5 ms, Appendix B)")
    p.add_argument("--stop-time", default="0.15 s", help="duration (default: 0.15 s, Appendix B)")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of FMUs (default: build/fmus, built on demand)")
    p.add_argument("--out", type=Path, default=Path("results/line-study"), help="result folder")
    p.add_argument("--backend", choices=("fmu", "in-process"), default="fmu", help=argparse.SUPPRESS)

    p = sub.add_parser("export-ssp", help="write a scenario's system as an SSP 1.0 package (SystemStructure.ssd "
                                          "and the FMUs) for other co-simulation masters")
    _add_common(p)
    p.add_argument("-o", "--output", dest="output", type=Path, required=True, metavar="FILE.ssp",
                   help="the package to write")

    p = sub.add_parser("export-fmu", help="write a scenario's system as one FMU (FMPy's container FMU) for tools "
                                          "that cannot wire TLM ports")
    _add_common(p)
    p.add_argument("-o", "--output", dest="output", type=Path, required=True, metavar="FILE.fmu",
                   help="the FMU to write")

    p = sub.add_parser("validate", help="check a scenario (and its parameters in the FMUs) without running it")
    _add_common(p)

    p = sub.add_parser("list", help="list the components with their ports, signals and parameters")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of FMUs (default: build/fmus)")
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    from . import interrupt
    from .errors import ScenarioError, SimulationError
    from .output import remove_stale_temporary

    interrupt.install()
    _Claimed.folder, _Claimed.done = None, ""
    try:
        remove_stale_temporary()
        return COMMANDS[args.command](args)
    except ScenarioError as e:
        _say(f"error: the scenario has {len(e.problems)} problem{'s' if len(e.problems) != 1 else ''}:")
        for problem in e.problems:
            _say(f"  {problem}")
        return EXIT_SCENARIO
    except SimulationError as e:
        if interrupt.state.pending is not None:  # a signal an FMU saw before the master did
            return _interrupted(interrupt.Interrupted(interrupt.state.pending, e.time))
        _say(f"error: the simulation failed: {e}")
        return EXIT_SIMULATION
    except interrupt.Interrupted as e:
        return _interrupted(e)
    except KeyboardInterrupt:  # before the handler was installed
        return _interrupted(interrupt.Interrupted(2))
    except BrokenPipeError:  # output piped into e.g. head
        sys.stderr.close()
        return 0
    finally:
        folder, _Claimed.folder = _Claimed.folder, None
        if folder is not None and folder.committed is None:
            folder.discard()
        interrupt.uninstall()


def _interrupted(e) -> int:
    """Say what an interrupted command left, and exit with 128 + the signal."""
    folder = _Claimed.folder
    if folder is not None and folder.committed is None:
        folder.discard()
        kept = (f"; {folder.target} is unchanged" if folder.target.exists()
                else f"; {folder.target} was not created")
    else:
        kept = ""
    done = f" with {_Claimed.done}" if _Claimed.done else ""
    _say(f"interrupted ({e}){e.where()}{done}; no results written{kept}")
    return e.exit_code


def _run(args) -> int:
    from . import runner
    from .recording import CsvRecorder
    from .results import write_run

    out = args.out if args.out is not None else Path("results") / args.scenario.stem
    folder = _claim(out, "run")
    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    prepared, result = runner.simulate(system, args.backend, _progress(),
                                       CsvRecorder(folder.path / "results.csv"))
    try:
        write_run(folder.path, prepared, result, args.backend)
        out = _commit(folder, out)
    except OSError as e:
        _say(f"error: cannot write the results to {out}: {e.strerror or e}")
        return EXIT_SIMULATION
    _warn(result.warnings)
    lines = ", ".join(f"{n}: {s.sections} sections" + (f" (wave speed {100 * s.wave_speed_deviation:+.2f} %)"
                                                       if s.wave_speed_deviation else "")
                      for n, s in prepared.lines.items())
    end = system.start_time + result.n_steps * prepared.step
    every = f", every {result.output_every} recorded" if result.output_every > 1 else ""
    print(f"{args.scenario}: {result.n_steps} steps of {prepared.step * 1e6:.4g} us to t = {end:.6g} s "
          f"in {result.wall_time:.2f} s ({result.n_steps / max(result.wall_time, 1e-9):.0f} steps/s{every})"
          + (f"; {lines}" if lines else ""))
    print(f"results: {out}/results.csv, {out}/run.json, {out}/plot.png")
    return 0


def _quantities(args, options: dict[str, str]) -> dict:
    """Command-line values with units (``--fmax '500 Hz'``) in SI, every problem at once."""
    from .errors import Location, Problem, ScenarioError
    from .units import Unit, UnitProblem, to_si

    units = {"s": Unit("s", (("s", 1),)), "Hz": Unit("Hz", (("s", -1),)), "A": Unit("A", (("A", 1),)),
             "m": Unit("m", (("m", 1),))}
    values, problems = {}, []
    for option, unit in options.items():
        raw = getattr(args, option.lstrip("-").replace("-", "_"))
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


def _identify(args) -> int:
    from . import runner
    from .errors import Location, Problem, ScenarioError
    from .identify import Settings, identify

    q = _quantities(args, {"--fmax": "Hz", "--estimation-step": "s", "--estimation-start": "s", "--current": "A"})
    problems = []
    if q["--estimation-step"] is not None and not q["--estimation-step"] > 0:
        problems.append(Problem(Location("--estimation-step", None, args.estimation_step), "must be > 0"))
    if q["--fmax"] is not None and not q["--fmax"] > 0:
        problems.append(Problem(Location("--fmax", None, args.fmax), "must be > 0"))
    if not args.band_db > 0:
        problems.append(Problem(Location("--band-db", None, str(args.band_db)), "must be > 0"))
    if not args.p0 > 0:
        problems.append(Problem(Location("--p0", None, str(args.p0)), "must be > 0"))
    try:
        initial = tuple(float(v) for v in args.initial.split(","))
        if len(initial) != 3:
            raise ValueError
    except ValueError:
        problems.append(Problem(Location("--initial", None, args.initial), "expected three numbers A1,A2,B"))
        initial = ()
    if problems:
        raise ScenarioError(problems)
    settings = Settings(input=args.input, output=args.output, band_db=args.band_db, f_max=q["--fmax"],
                        estimation_step=q["--estimation-step"], estimation_start=q["--estimation-start"],
                        current=q["--current"], initial=initial, p0=args.p0,
                        gain_offset=0.0 if args.exact_projection else 1.0)
    out = args.out if args.out is not None else Path("results") / f"{args.scenario.stem}-identify"
    folder = _claim(out, "identify")
    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    summary = identify(system, settings, folder.path, args.backend, _progress())
    out = _commit(folder, out)
    band = summary["pulse_test"]["band_end_hz"]
    print(f"{args.scenario}: {summary['output']} / {summary['input']}: trusted band up to "
          f"{f'{band:.0f} Hz' if band is not None else 'the top of the grid'}")
    for r in summary["pulse_test"]["resonances"]:
        zeta = f", damping {r['damping_ratio']:.3f}" if r["damping_ratio"] is not None else ""
        print(f"  resonance at {r['frequency_hz']:.1f} Hz{zeta}")
    if summary.get("natural_frequency_hz"):
        print(f"  estimated model: natural frequency {summary['natural_frequency_hz']:.1f} Hz, damping "
              f"{summary['damping_ratio']:.3f}")
    lumped = summary["linear_models"].get("lumped_mass")
    if lumped:
        print(f"  lumped-mass linear model at {summary['linear_models']['current'] * 1e3:g} mA: "
              f"{lumped['natural_frequency_hz']:.1f} Hz, damping {lumped['damping_ratio']:.3f}")
    print(f"results: {out}/ (frequency_response.csv, identified.json, bode.png, estimation.png, "
          f"linear_vs_cosim.png, results.csv, run.json, plot.png)")
    return 0


def _sweep(args) -> int:
    import dataclasses

    from .errors import Location, Problem, ScenarioError
    from .sweep import Sweep, load_sweep_file, parse_grid, run_sweep

    if args.workers is not None and args.workers < 1:
        raise ScenarioError([Problem(Location("--workers", None, str(args.workers)), "must be at least 1")])
    from .schema import read_yaml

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
            raise ScenarioError([Problem(Location("--grid", None, ""), "a sweep of a scenario needs at least one "
                                                                       "--grid axis (or give a sweep file)")])
        sweep = Sweep(args.scenario.resolve(), axes)
    sweep = dataclasses.replace(sweep, fixed=tuple(args.overrides), input=args.input or sweep.input,
                                output=args.output or sweep.output)
    out = args.out if args.out is not None else Path("results") / f"{args.scenario.stem}-sweep"
    folder = _claim(out, "sweep")
    bar = _progress("sweep", "points")

    def progress(done, total):
        _Claimed.done = f"{done} of {total} points done"
        bar(done, total)

    records = run_sweep(sweep, folder.path, args.workers, args.scheduler, args.fmu_dir, progress, say=_say)
    out = _commit(folder, out)
    failed = [r for r in records if r["status"] != "ok"]
    print(f"{args.scenario}: {len(records)} points, {len(records) - len(failed)} ok, {len(failed)} failed; "
          f"table: {out}/sweep.csv, plot: {out}/sweep.png, runs: {out}/point-NNN/")
    for r in failed:
        print(f"  failed: {' '.join(r['overrides'])}: {r['error']}")
    return EXIT_SIMULATION if failed else 0


def _tune(args) -> int:
    from . import control, runner, tuning
    from .errors import Location, Problem, ScenarioError
    from .units import UnitProblem, to_si

    q = _quantities(args, {"--step-current": "A"})
    problems = []
    if not q["--step-current"]:
        problems.append(Problem(Location("--step-current", None, args.step_current), "must not be zero"))
    if not args.ftol > 0:
        problems.append(Problem(Location("--ftol", None, str(args.ftol)), "must be > 0"))
    if args.max_evaluations < 1:
        problems.append(Problem(Location("--max-evaluations", None, str(args.max_evaluations)), "must be >= 1"))
    if args.workers < 1:
        problems.append(Problem(Location("--workers", None, str(args.workers)), "must be at least 1"))
    params = tuple(g.strip() for g in args.params.split(",") if g.strip())
    wrong = [g for g in params if g not in control.GAINS]
    if wrong or not params:
        problems.append(Problem(Location("--params", None, args.params),
                                f"{', '.join(wrong) or 'nothing'}: the gains to vary are some of Kp, Ki, Kd"))
    if problems:
        raise ScenarioError(problems)
    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    loop = control.find_loop(system, args.controller)
    inst = system.instances[loop.controller]
    missing = [g for g in control.GAINS + ("offset",) if g not in inst.parameters]
    if missing:
        raise ScenarioError([Problem(inst.where, f"{loop.controller} ({inst.type.name}) has no parameter "
                                                 f"{', '.join(missing)}: tune tunes a PID (Kp, Ki, Kd, offset)")])
    start = None
    if args.start is not None:
        texts = [s.strip() for s in args.start.split(",")]
        if len(texts) != 3:
            raise ScenarioError([Problem(Location("--start", None, args.start), "expected three gains KP,KI,KD")])
        start = {}
        for g, text in zip(control.GAINS, texts):
            try:
                start[g] = to_si(text, inst.unit(g))
            except UnitProblem as e:
                problems.append(Problem(Location("--start", None, text), f"{g}: {e}"))
        if problems:
            raise ScenarioError(problems)
    elif any(inst.parameters[g] for g in control.GAINS):
        start = {g: float(inst.parameters[g]) for g in control.GAINS}

    def show(ev):
        ise = ev.figures["ise"]
        _say(f"  {len(found) + 1:4d}  " + "  ".join(f"{g} {ev.gains[g]:.6g}" for g in control.GAINS)
             + f"  ISE {ise:.6g}" + ("" if ev.status == "ok" else f"  ({ev.status}: {ev.error})"))
        found.append(ev)
        _Claimed.done = f"{len(found)} evaluations done"

    found: list = []
    out = args.out if args.out is not None else Path("results") / f"{args.scenario.stem}-tune"
    folder = _claim(out, "tune")
    _say(f"{args.scenario}: open-loop {q['--step-current'] * 1e3:g} mA step, Ziegler-Nichols gains, "
         + ("then Powell" if args.method == "powell" else "their ISE"))
    with contextlib.ExitStack() as stack:
        batch = None
        if args.workers > 1 or args.scheduler:
            from .parallel import dask_client

            client = stack.enter_context(dask_client(args.workers, args.scheduler))
            fmu = str(args.fmu_dir.resolve()) if args.fmu_dir else os.environ.get("SERVO_FMU_DIR")
            scenario = str(args.scenario.resolve())

            def batch(gain_sets):
                futures = client.map(control.evaluate_task, [scenario] * len(gain_sets),
                                     [list(args.overrides)] * len(gain_sets), [fmu] * len(gain_sets),
                                     [loop.controller] * len(gain_sets), gain_sets,
                                     [args.backend] * len(gain_sets), pure=False)
                return client.gather(futures)

            _say(f"  independent evaluations on {len(client.scheduler_info()['workers'])} Dask workers")
        try:
            result = control.tune(system, loop, args.method, q["--step-current"], start, args.ftol,
                                  args.max_evaluations, args.backend, progress=show, params=params, batch=batch,
                                  seed_grid=args.seed_grid)
        except ValueError as e:  # the open-loop response has no reaction curve
            _say(f"error: Ziegler-Nichols needs a reaction curve: {e}")
            return EXIT_SIMULATION
    keep = {}
    for label, ev in ([("start", result.start)] if result.start is not None else []) + \
            [(f"Ziegler-Nichols {k}", e) for k, e in result.ziegler_nichols.items()] + \
            ([("Powell best", result.best)] if args.method == "powell" and result.best is not None else []):
        changes = {(loop.controller, g): v for g, v in ev.gains.items()}
        keep[label] = control.evaluate(system, loop, changes, args.backend, keep=True)
    t, y = control.open_loop_step(system, loop, q["--step-current"], args.backend)
    data = tuning.write(folder.path, system, loop, result, args.method, keep, (t, y))
    out = _commit(folder, out)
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
        print(f"  {label:<20} " + "  ".join(f"{g} = {b['gains'][g]:.6g} {units[g]}" for g in control.GAINS)
              + f"  ISE = {ise} {units['ise']}")
    if data["powell"]:
        print(f"  Powell: {data['powell']['evaluations']} evaluations ({data['powell']['message']})")
    if data["best"]:
        print(f"  best: {data['best']['method']}, ISE {data['best']['ise']:.6g}")
    print(f"results: {out}/ (gains.json, history.csv, reaction.png, tune.png)")
    return 0


def _compare(args) -> int:
    from . import compare

    out = args.out if args.out is not None else Path("results") / args.comparison.stem
    folder = _claim(out, "compare")
    comparison = compare.load(args.comparison)
    _say(f"{args.comparison}: {len(comparison.cases)} cases")
    rows = compare.run(comparison, folder.path, args.fmu_dir, args.backend, say=_say)
    unit = json.loads((folder.path / "compare.json").read_text())["unit"]
    out = _commit(folder, out)
    print(f"{args.comparison}: {comparison.variable}")
    print(compare.table(rows, unit))
    print(f"results: {out}/ (compare.png, compare.csv, compare.json, one folder per case)")
    return 0


def _plant(args, system):
    """Numerator, denominator, output unit and a description of the plant given by --model,
    --plant or the scenario's ``plant``."""
    from .errors import Location, Problem, ScenarioError
    from .units import Unit

    if args.plant is None and args.model is None:
        plant = system.scenario.plant
        if plant is None:
            raise ScenarioError([Problem(Location(str(system.scenario.path), None, "plant"),
                                         "no plant model: give --model identified.json, --plant NUM/DEN, or a "
                                         "'plant: {numerator: [...], denominator: [...]}' in the scenario")])
        return list(plant.numerator), list(plant.denominator), None, f"{plant.where}"
    if args.plant is not None:
        where = Location("--plant", None, args.plant)
        try:
            num, den = args.plant.split("/")
            numerator = _coefficients(num.split(","))
            denominator = _coefficients(den.split(","))
        except ValueError:
            raise ScenarioError([Problem(where, "expected NUM/DEN, comma-separated coefficients, highest power "
                                                "first: '1.45e6/1,35,4.69e5'")]) from None
        return numerator, denominator, None, f"--plant {args.plant}"
    from .schema import read_text

    where = Location(str(args.model), None, "continuous")
    text = read_text(args.model, "model file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ScenarioError([Problem(Location(str(args.model), e.lineno, ""), f"not JSON: {e.msg}")]) from None
    except RecursionError:
        raise ScenarioError([Problem(Location(str(args.model), None, ""), "not JSON: nested too deeply")]) from None
    block = data.get("continuous") if isinstance(data, dict) else None
    try:
        numerator, denominator = _coefficients(block["numerator"]), _coefficients(block["denominator"])
    except (TypeError, KeyError, ValueError):
        raise ScenarioError([Problem(where, "no continuous model here: give the identified.json of "
                                            "'orchestrate identify' whose estimate has a continuous form")]) from None
    units = data.get("units")
    unit = units.get("output") if isinstance(units, dict) else None
    known = {"m/s": Unit("m/s", (("m", 1), ("s", -1))), "m": Unit("m", (("m", 1),))}
    return numerator, denominator, known.get(unit), f"{args.model} ({data.get('output')} per A)"


def _coefficients(values) -> list[float]:
    """A transfer function's coefficients: a non-empty list of finite numbers, else ValueError."""
    if not isinstance(values, (list, tuple)) or not values or len(values) > 20:
        raise ValueError(values)
    found = [float(v) for v in values if not isinstance(v, bool)]
    if len(found) != len(values) or not all(math.isfinite(v) for v in found):
        raise ValueError(values)
    return found


def _vss_check(args) -> int:
    from . import control, runner, vss_report
    from .errors import Location, Problem, ScenarioError

    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    loop = control.find_loop(system, args.controller)
    inst = system.instances[loop.controller]
    if "c1" not in inst.parameters or "order" not in inst.parameters:
        raise ScenarioError([Problem(inst.where, f"{loop.controller} ({inst.type.name}) is not a VSS controller "
                                                 f"(no sliding plane c1, order)")])
    numerator, denominator, model_unit, source = _plant(args, system)
    where = (Location("--plant", None, args.plant) if args.plant else Location(str(args.model), None, "") if args.model
             else system.scenario.plant.where)
    try:
        numerator, denominator, note = control.plant_for(inst.signal_unit, numerator, denominator, model_unit)
        conditions = control.vss_conditions(inst.parameters, numerator, denominator)
    except ValueError as e:
        raise ScenarioError([Problem(where, str(e))]) from None
    out = args.out if args.out is not None else Path("results") / f"{args.scenario.stem}-vss"
    folder = _claim(out, "vss-check")
    vss_report.write(folder.path, system, loop, conditions, numerator, denominator, source, note, args.backend)
    out = _commit(folder, out)
    print(f"{args.scenario}: sliding plane of {loop.controller} against {source}" + (f", {note}" if note else ""))
    for c in conditions:
        print(f"  {'holds ' if c.holds else 'FAILS '} {c.equation}: {c.text}: {c.value:.6g} vs {c.bound:.6g}")
    failed = [c for c in conditions if not c.holds]
    print("  the sliding plane exists" if not failed else
          f"  {len(failed)} condition{'s' if len(failed) > 1 else ''} fail: no sliding regime is guaranteed")
    print(f"results: {out}/ (vss_check.json, phase.png, results.csv, run.json, plot.png)")
    return 0


def _line_study(args) -> int:
    from . import line_study
    from .errors import Location, Problem, ScenarioError

    try:
        values = _quantities(args, {"--length": "m", "--diameter": "m", "--fdm-step": "s", "--stop-time": "s"})
        problems = [Problem(Location(option, None, getattr(args, option.lstrip("-").replace("-", "_"))),
                            "must be > 0") for option, value in values.items() if not value > 0]
    except ScenarioError as e:  # with the section counts' problems below, all at once
        values, problems = {}, list(e.problems)
    for option in ("--sections", "--fdm-sections"):
        if getattr(args, option.lstrip("-").replace("-", "_")) < 2:
            problems.append(Problem(Location(option, None, str(getattr(args, option.lstrip("-").replace("-", "_")))),
                                    "must be at least 2"))
    if problems:
        raise ScenarioError(problems)
    study = line_study.Study(length=values["--length"], diameter=values["--diameter"], sections=args.sections,
                             fdm_sections=args.fdm_sections, fdm_step=values["--fdm-step"],
                             stop_time=values["--stop-time"])
    out = args.out
    folder = _claim(out, "line-study")
    data = line_study.run(study, folder.path, args.fmu_dir, args.backend, say=_say)
    out = _commit(folder, out)
    inch = line_study.INCH
    print(f"line study: {study.length / inch:g}-inch line, {study.diameter / inch:g}-inch bore, c0/(4L) = "
          f"{data['study']['c0_over_4L_hz']:.2f} Hz; the inlet pressure's oscillation:")
    print(line_study.table(data))
    print(f"results: {out}/ (line_study.png, line_study.csv, line_study.json)")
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


def _export(args) -> int:
    """``export-ssp`` and ``export-fmu``: the scenario's system for other FMI tools."""
    from . import runner

    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=_say)
    if args.command == "export-ssp":
        from .ssp import export_ssp

        done = export_ssp(system, args.output, say=_say)
        print(f"{args.scenario}: {len(done.components)} components, {done.connections} connections, step "
              f"{done.step:.9g} s (libcosim, which truncates to whole ns: {int(done.step * 1e9)} ns), stop time "
              f"{done.stop_time:g} s -> {done.path}")
    else:
        from .container import export_fmu

        done = export_fmu(system, args.output, say=_say)
        print(f"{args.scenario}: {len(system.instances)} components in one FMU, fixed step {done.step:.9g} s (step "
              f"it at a multiple), outputs {', '.join(done.outputs)}, {done.parameters} parameters -> {done.path}")
    return 0


COMMANDS = {"run": _run, "identify": _identify, "sweep": _sweep, "tune": _tune, "compare": _compare,
            "vss-check": _vss_check, "line-study": _line_study, "export-ssp": _export, "export-fmu": _export,
            "validate": _validate, "list": _list}
"""The function each subcommand runs."""


if __name__ == "__main__":
    sys.exit(main())
