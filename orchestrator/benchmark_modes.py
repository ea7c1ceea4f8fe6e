"""The benchmark's other modes (:mod:`orchestrator.benchmark`): the parallel sweep and tune, and
the parallel stepping of a large system; each a ratio measured side by side in one run."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .benchmark import DEFAULT
from .core import runner


def sweep_ratio(workers: int) -> int:
    import tempfile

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


def chain_scenario(circuits: int, sections: int) -> str:
    """A scenario of ``circuits`` copies of the pulse test's circuit (valve, two 100-inch lines of
    ``sections`` sections, cylinder), side by side: a system large enough to step in parallel."""
    lines = ["description: parallel stepping benchmark", "stop_time: 100 ms", "step: auto", "components:"]
    links, record = [], []
    for k in range(circuits):
        lines += [f"  signal{k}: {{type: SignalSource, parameters: {{kind: trapezoid, amplitude: {3 + k} mA}}}}",
                  f"  valve{k}: {{type: Servovalve, parameters: {{supply_pressure: 500 psi}}}}",
                  f"  line{k}a: {{type: Line, parameters: {{length: 100 in, sections: {sections}}}}}",
                  f"  line{k}b: {{type: Line, parameters: {{length: 100 in, sections: {sections}}}}}",
                  f"  cylinder{k}: {{type: Cylinder, parameters: {{mass: 100 lb}}}}"]
        links += [f"  - [signal{k}.y, valve{k}.i]", f"  - [valve{k}.A, line{k}a.a]", f"  - [line{k}a.b, cylinder{k}.A]",
                  f"  - [cylinder{k}.B, line{k}b.a]", f"  - [line{k}b.b, valve{k}.B]"]
        record += [f"cylinder{k}.x", f"line{k}a.p_mid"]
    return "\n".join(lines + ["connections:"] + links + [f"record: [{', '.join(record)}]"]) + "\n"


def parallel_ratio(repeat: int, circuits: int = 8, sections: int = 250) -> int:
    """The chain (:func:`chain_scenario`) in-process on one thread and on two, alternating, the
    best of ``repeat`` each; the ratio, and whether the records are the same bit for bit."""
    import os
    import tempfile


    from .core import stepping

    with tempfile.TemporaryDirectory(prefix="servo_bench_") as tmp:
        path = Path(tmp) / "chain.yaml"
        path.write_text(chain_scenario(circuits, sections))
        system = runner.load(path, say=lambda message: None)
        best, data = {1: float("inf"), 2: float("inf")}, {}
        saved = os.environ.get(stepping.THREADS_VARIABLE)
        try:
            for _ in range(repeat):
                for threads in best:
                    os.environ[stepping.THREADS_VARIABLE] = str(threads)
                    prepared, result = runner.simulate(system, "in-process")
                    best[threads], data[threads] = min(best[threads], result.wall_time), result.data
        finally:
            os.environ.pop(stepping.THREADS_VARIABLE) if saved is None else os.environ.update(
                {stepping.THREADS_VARIABLE: saved})
    same = data[1].tobytes() == data[2].tobytes()
    steps = result.n_steps
    print(f"{circuits} pulse-test circuits side by side ({2 * circuits} lines of {sections} sections, "
          f"{len(system.instances)} instances), {steps} steps in-process: 1 thread "
          f"{best[1] / steps * 1e6:.2f} us/step, 2 threads {best[2] / steps * 1e6:.2f} us/step, speed-up "
          f"{best[1] / best[2]:.2f} (compiled loop: {stepping.COMPILED}); records identical bit for bit: {same}")
    return 0 if same else 1
