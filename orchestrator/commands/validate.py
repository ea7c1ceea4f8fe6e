"""``orchestrate validate SCENARIO``: check a scenario, and its parameters in the FMUs, without running it."""

from __future__ import annotations

from . import add_scenario_arguments, load_system, say

NAME = "validate"
HELP = "check a scenario (and its parameters in the FMUs) without running it"
ORDER = 100


def add_arguments(p) -> None:
    add_scenario_arguments(p)


def run(args) -> int:
    from ..core import runner
    from ..core.master import prepare

    system = load_system(args)
    prepared = prepare(system, runner.backend("fmu"))
    prepared.close()
    print(f"{args.scenario}: valid; {len(system.instances)} components, {len(system.scenario.connections)} "
          f"connections, step {prepared.step * 1e6:.6g} us, {prepared.n_steps} steps to "
          f"t = {system.start_time + prepared.n_steps * prepared.step:.6g} s")
    for name, s in prepared.lines.items():
        print(f"  {name}: {s.sections} sections{' (chosen from the step)' if s.sections_chosen else ''}, "
              f"wave speed deviation {100 * s.wave_speed_deviation:+.3f} %")
    return 0
