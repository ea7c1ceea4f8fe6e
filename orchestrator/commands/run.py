"""``orchestrate run SCENARIO``: run a scenario and write ``results.csv``, ``run.json`` and ``plot.png``."""

from __future__ import annotations

from pathlib import Path

from . import (EXIT_SIMULATION, add_backend, add_scenario_arguments, claim, commit, load_system, out_folder, progress,
               say, warn)

NAME = "run"
HELP = "run a scenario and write results.csv, run.json and plot.png"
ORDER = 10


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>)")
    add_backend(p, shown=True)


def run(args) -> int:
    from ..core.figures import PlotWorker

    plotter = PlotWorker()  # matplotlib imported beside the run, on a free core, from now on
    try:
        from ..core import runner
        from ..core.recording import CsvRecorder
        from ..core.results import write_run

        out = out_folder(args)
        folder = claim(out, "run")
        system = load_system(args)
        prepared, result = runner.simulate(system, args.backend, progress(), CsvRecorder(folder.path / "results.csv"))
        try:
            write_run(folder.path, prepared, result, args.backend, plotter=plotter)
            out = commit(folder, out)
        except OSError as e:
            say(f"error: cannot write the results to {out}: {e.strerror or e}")
            return EXIT_SIMULATION
    finally:
        plotter.close()
    warn(result.warnings)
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
