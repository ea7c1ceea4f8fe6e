"""Benchmarks, each a ratio measured side by side in one run, so that machine speed cancels out.

    python -m orchestrator.benchmark [SCENARIO ...] [--repeat N]
    python -m orchestrator.benchmark --sweep [--workers 2]
    python -m orchestrator.benchmark --tune [--workers 2]
    python -m orchestrator.benchmark --binaries [SCENARIO ...] [--repeat N]

The first runs each scenario (default: the pulse test and the step response) through both
backends, alternating, ``N`` times each, and reports the best wall time of the loop, the steps
per wall second and the ratio FMU/in-process. ``--sweep`` runs the same 8-point sweep (the pulse
test at 3 to 10 mA) on one worker and on ``--workers`` workers, reports the wall times and their
ratio, and checks that every point's ``results.csv`` is the same both times. ``--tune`` runs
the independent evaluations of ``orchestrate tune --seed-grid`` (the three Ziegler-Nichols loops
and a 9-point grid of Kp and Ki, on pid_velocity.yaml) here and on ``--workers``
Dask workers, reports both wall times and their ratio, and checks that the ISEs agree.
``--binaries`` builds the FMUs a second time with pythonfmu 0.7.0's own binary (into a temporary
folder) and runs each scenario through the project's binary, through pythonfmu's and in-process,
alternating, and reports the steps per wall second, each binary's ratio to in-process and the
real-time factor, and checks that the three records are the same.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .core import runner

DEFAULT = [Path("scenarios/pulse_test.yaml"), Path("scenarios/step_response.yaml")]


def measure(path: Path, repeat: int) -> dict:
    system = runner.load(path, say=lambda message: print(message, file=sys.stderr))
    best = {"fmu": float("inf"), "in-process": float("inf")}
    steps = 0
    for _ in range(repeat):
        for backend in best:
            prepared, result = runner.simulate(system, backend)
            best[backend] = min(best[backend], result.wall_time)
            steps = result.n_steps
    span = system.stop_time - system.start_time
    return {"scenario": str(path), "steps": steps, "step_us": prepared.step * 1e6,
            "steps_per_simulated_second": steps / span, **{f"wall_{k}": v for k, v in best.items()}}


def sweep_ratio(workers: int) -> int:
    import tempfile
    import time

    from .analyses.grid_sweep import Sweep, parse_grid, run_sweep

    sweep = Sweep(DEFAULT[0].resolve(), parse_grid(["signal.amplitude=" + ",".join(f"{i} mA" for i in range(3, 11))]))
    times, outs = {}, {}
    with tempfile.TemporaryDirectory(prefix="servo_bench_") as tmp:
        for n in (1, workers):
            outs[n] = Path(tmp) / f"w{n}"
            started = time.perf_counter()
            run_sweep(sweep, outs[n], workers=n, say=lambda message: None)
            times[n] = time.perf_counter() - started
        same = all((outs[1] / f"point-{k:03d}" / "results.csv").read_bytes()
                   == (outs[workers] / f"point-{k:03d}" / "results.csv").read_bytes() for k in range(8))
    print(f"8-point sweep of {sweep.scenario.name}: 1 worker {times[1]:.1f} s, {workers} workers "
          f"{times[workers]:.1f} s, ratio {times[workers] / times[1]:.2f} (cluster start-up included); "
          f"per-point results identical: {same}")
    return 0 if same else 1


def tune_ratio(workers: int) -> int:
    import time

    from .analyses import control_design as control
    from .core.parallel import dask_client

    path = Path("scenarios/pid_velocity.yaml").resolve()
    system = runner.load(path, say=lambda message: print(message, file=sys.stderr))
    loop = control.find_loop(system)
    times, ises = {}, {}
    for n in (1, workers):
        started = time.perf_counter()
        if n == 1:
            found = control.tune(system, loop, "powell", 5e-3, None, max_evaluations=1, params=("Kp", "Ki"),
                                 seed_grid=True)
        else:
            with dask_client(n) as client:
                task = control.EvaluationTask(system, loop.controller)

                def batch(gain_sets):
                    return client.gather(client.map(task, gain_sets, pure=False))

                found = control.tune(system, loop, "powell", 5e-3, None, max_evaluations=1, params=("Kp", "Ki"),
                                     seed_grid=True, batch=batch)
        times[n] = time.perf_counter() - started
        ises[n] = [e.figures["ise"] for e in list(found.ziegler_nichols.values()) + found.seeds]
    same = ises[1] == ises[workers]
    print(f"tune --seed-grid on {path.name} (3 Ziegler-Nichols + 9 seed runs, 1 Powell run): here "
          f"{times[1]:.1f} s, {workers} Dask workers {times[workers]:.1f} s, ratio {times[workers] / times[1]:.2f} "
          f"(cluster start-up included); ISEs identical: {same}")
    return 0 if same else 1


def binaries_ratio(paths: list[Path], repeat: int) -> int:
    import shutil

    import build_fmus

    from .core.output import temporary_folder

    stock = temporary_folder("stock-fmus")
    same = True
    try:
        build_fmus.build_all(stock, say=lambda message: None, native=False)
        print(f"{'scenario':24} {'steps':>6} {'own binary':>16} {'pythonfmu binary':>17} {'in-process':>16} "
              f"{'own/in-proc':>11} {'pythonfmu/in-proc':>17} {'realtime, own':>13}")
        for path in paths:
            systems = {"own": runner.load(path, say=lambda m: None), "pythonfmu": runner.load(path, fmu_dir=stock,
                                                                                            say=lambda m: None)}
            best = {"own": float("inf"), "pythonfmu": float("inf"), "in-process": float("inf")}
            records = {}
            for _ in range(repeat):
                for kind in best:
                    system = systems["own" if kind == "in-process" else kind]
                    _, result = runner.simulate(system, "in-process" if kind == "in-process" else "fmu")
                    best[kind] = min(best[kind], result.wall_time)
                    records[kind] = result.data
            steps = result.n_steps
            same = same and all((records[k] == records["in-process"]).all() for k in records)
            span = steps * (result.time[1] - result.time[0])
            print(f"{path.name:24} {steps:6d} {steps / best['own']:9.0f} step/s {steps / best['pythonfmu']:10.0f} "
                  f"step/s {steps / best['in-process']:9.0f} step/s {best['own'] / best['in-process']:10.2f}x "
                  f"{best['pythonfmu'] / best['in-process']:16.2f}x {span / best['own']:12.3f}x")
        print(f"(best of {repeat} runs each, alternating; records identical: {same})")
    finally:
        shutil.rmtree(stock, ignore_errors=True)
    return 0 if same else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--repeat", type=int, default=3, help="runs per backend (the best counts)")
    parser.add_argument("--sweep", action="store_true", help="measure the sweep's parallel speed-up instead")
    parser.add_argument("--tune", action="store_true", help="measure tune's parallel evaluations instead")
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default: 2)")
    parser.add_argument("--binaries", action="store_true",
                        help="the project's FMI binary against pythonfmu's and in-process, side by side")
    args = parser.parse_args(argv)
    if args.binaries:
        return binaries_ratio(args.scenarios, args.repeat)
    if args.sweep:
        return sweep_ratio(args.workers)
    if args.tune:
        return tune_ratio(args.workers)
    print(f"{'scenario':34} {'steps':>7} {'step':>9} {'FMU':>15} {'in-process':>15} {'FMU/in-proc':>11} "
          f"{'FMU realtime':>12}")
    for path in args.scenarios:
        m = measure(path, args.repeat)
        fmu, inproc = m["wall_fmu"], m["wall_in-process"]
        print(f"{Path(m['scenario']).name:34} {m['steps']:7d} {m['step_us']:7.2f}us "
              f"{m['steps'] / fmu:9.0f} step/s {m['steps'] / inproc:9.0f} step/s {fmu / inproc:10.2f}x "
              f"{(m['steps'] / m['steps_per_simulated_second']) / fmu:11.3f}x")
    print("(best of", args.repeat, "runs per backend; 'FMU realtime' = simulated seconds per wall second)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
