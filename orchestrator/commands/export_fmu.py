"""``orchestrate export-fmu SCENARIO -o FILE.fmu``: the system as one FMU, FMPy's container FMU
(:mod:`orchestrator.exports.system_fmu`)."""

from __future__ import annotations

from pathlib import Path

from . import add_scenario_arguments, say

NAME = "export-fmu"
HELP = "write a scenario's system as one FMU (FMPy's container FMU) for tools that cannot wire TLM ports"
ORDER = 90


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("-o", "--output", dest="output", type=Path, required=True, metavar="FILE.fmu",
                   help="the FMU to write")


def run(args) -> int:
    from ..core import runner
    from ..exports.system_fmu import export_fmu

    system = runner.load(args.scenario, args.overrides, args.fmu_dir, say=say)
    done = export_fmu(system, args.output, say=say)
    print(f"{args.scenario}: {len(system.instances)} components in one FMU, fixed step {done.step:.9g} s (step "
          f"it at a multiple), outputs {', '.join(done.outputs)}, {done.parameters} parameters -> {done.path}")
    return 0
