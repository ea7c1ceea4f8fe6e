"""Benchmark of the master loop: the FMUs against the same models in-process, side by side.

    python -m orchestrator.benchmark [SCENARIO ...] [--repeat N]

For each scenario (default: the pulse test and the step response) it runs both backends,
alternating, ``N`` times each, and reports the best wall time of the loop, the steps per wall
second, the steps per second of simulated time the scenario needs, and the ratio FMU/in-process
measured in the same run, so that machine speed cancels out of the ratio.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import runner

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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", type=Path, default=DEFAULT)
    parser.add_argument("--repeat", type=int, default=3, help="runs per backend (the best counts)")
    args = parser.parse_args(argv)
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
