"""``orchestrate export-ssp SCENARIO -o FILE.ssp``: the system as an SSP 1.0 package
(:mod:`orchestrator.exports.ssp`)."""

from __future__ import annotations

from . import add_output_file, add_scenario_arguments, load_system, say

NAME = "export-ssp"
HELP = ("write a scenario's system as an SSP 1.0 package (SystemStructure.ssd and the FMUs) for other "
        "co-simulation masters")
ORDER = 80


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    add_output_file(p, "FILE.ssp", "the package to write")


def run(args) -> int:
    from ..exports.ssp import export_ssp

    system = load_system(args)
    done = export_ssp(system, args.output, say=say)
    print(f"{args.scenario}: {len(done.components)} components, {done.connections} connections, step "
          f"{done.step:.9g} s (libcosim, which truncates to whole ns: {int(done.step * 1e9)} ns), stop time "
          f"{done.stop_time:g} s -> {done.path}")
    return 0
