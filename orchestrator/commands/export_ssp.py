"""``orchestrate export-ssp SCENARIO -o FILE.ssp``: the system as an SSP 1.0 package
(:mod:`orchestrator.exports.ssp`)."""

from __future__ import annotations

from . import add_output_file, add_scenario_arguments, export

NAME = "export-ssp"
HELP = ("write a scenario's system as an SSP 1.0 package (SystemStructure.ssd and the FMUs) for other "
        "co-simulation masters")
ORDER = 80


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    add_output_file(p, "FILE.ssp", "the package to write")


def run(args) -> int:
    from ..exports.ssp import export_ssp

    return export(args, export_ssp)
