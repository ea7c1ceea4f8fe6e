"""``orchestrate export-fmu SCENARIO -o FILE.fmu``: the system as one FMU, whose binary is the
project's own (:mod:`orchestrator.exports.system_fmu`)."""

from __future__ import annotations

from . import add_output_file, add_scenario_arguments, export

NAME = "export-fmu"
HELP = ("write a scenario's system as one FMI 2.0 FMU (the project's own binary, which holds the component FMUs) "
        "for tools that cannot wire TLM ports")
ORDER = 90


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    add_output_file(p, "FILE.fmu", "the FMU to write")


def run(args) -> int:
    from ..exports.system_fmu import export_fmu

    return export(args, export_fmu)
