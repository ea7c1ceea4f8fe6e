"""``orchestrate export-fmu``: a scenario's system as one FMI 2.0 co-simulation FMU.

    orchestrate export-fmu SCENARIO -o FILE.fmu [--set INSTANCE.PARAM=VALUE ...]

For tools that cannot wire TLM ports by hand. The FMU's binary is the project's own,
``fmus/native/system_fmi2.c`` (C99, libc and libdl only), compiled here with the system's C
compiler (:mod:`orchestrator.core.native`, as ``build_fmus.py`` compiles the components' binary).
It holds every component FMU, unpacked once per type under ``resources/<Type>/``, and reads the
system from ``resources/servo-line-system.txt`` (:mod:`orchestrator.exports.container` writes it
and the model description). When it is instantiated it loads and instantiates every component
FMU; one that cannot be (a missing or broken binary, a failed ``fmi2Instantiate``) makes
``fmi2Instantiate`` log why, naming the component, and return NULL.

At each internal step, the master's step, it steps every component from the values set at the
previous communication point and only then carries the outputs over: the Jacobi exchange of
:mod:`orchestrator.core.master`, exact with TLM coupling, and the order of calls of FMPy's
container FMU (0.3.32), which the export used before, so that the results are the same bit for
bit. When initialisation ends it carries the values over once, in the master's initialisation
order (C-type components first, then each component after those that feed it), so that each
component's start outputs are read after its inputs were set, as the master does.

Its variables: ``time``, every recorded variable of the scenario as an output (``cylinder.v``),
and every parameter of every component as a parameter (``line_a.length``) whose start value is
the one ``orchestrate run`` sets (SI; the lines' sections and step as the step choice gave them).
A host steps it at any whole multiple of the step (``canHandleVariableCommunicationStepSize`` is
false; another step is refused with both numbers); a step of at most 1e-9 of it, a host's
rounding remainder at the end of its run, is accepted and does nothing. Its default experiment
runs a whole number of steps, a multiple of 500 (:data:`~.container.HOST_INTERVALS`), at least
the scenario's duration.

It cannot feed an output through within a step: a system with a one-section line or a volume
(whose waves pass from one port to the other at the same instant) is exported with a warning,
as for SSP (:mod:`orchestrator.exports.ssp`).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..core import native
from ..core.errors import Location, Problem, ScenarioError
from ..core.output import temporary
from ..core.system import System
from .container import CONFIGURATION, IDENTIFIER, Plan, configuration, model_description, plan
from .files import checked_output, stamp, write_atomically
from .ssp import feedthrough_warnings, resolved_parameters

SOURCE = native.SOURCES / "system_fmi2.c"


@dataclass(frozen=True)
class ExportedFmu:
    path: Path
    step: float
    stop_time: float
    """The default experiment's end [s]."""
    outputs: tuple[str, ...]
    parameters: int
    warnings: tuple[str, ...]
    components: int = 0

    def summary(self) -> str:
        """What was written, on one line, for people."""
        return (f"{self.components} components in one FMU, fixed step {self.step:.9g} s (step it at a multiple), "
                f"default experiment to {self.stop_time:.6g} s ({round(self.stop_time / self.step)} steps), "
                f"outputs {', '.join(self.outputs)}, {self.parameters} parameters -> {self.path}")


def _binary(folder: Path, path: Path) -> Path:
    """The system FMU's binary compiled into ``folder``."""
    compiler = native.c_compiler()
    if compiler is None:
        raise ScenarioError([Problem(Location("-o", None, str(path)), "the system FMU's binary is compiled from C "
                                     f"({SOURCE.name}) and no C compiler was found ($CC, cc or gcc): install one "
                                     "(apt-get install gcc) and export again")])
    return native.compile_library(SOURCE, folder / f"{IDENTIFIER}.so", compiler)


def _unpack(z: zipfile.ZipFile, fmu: Path, folder: str) -> None:
    """Every file of the FMU ``fmu`` into the archive ``z``, under ``folder/``."""
    with zipfile.ZipFile(fmu) as source:
        for item in source.infolist():
            if item.is_dir():
                continue
            info = zipfile.ZipInfo(f"{folder}/{item.filename}", item.date_time)
            info.external_attr, info.compress_type = item.external_attr, zipfile.ZIP_DEFLATED
            z.writestr(info, source.read(item))


def _write(target: Path, p: Plan, binary: Path) -> None:
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", model_description(p))
        z.write(binary, f"binaries/linux64/{IDENTIFIER}.so")
        z.writestr(f"resources/{CONFIGURATION}", configuration(p))
        for folder, fmu in sorted({c.folder: c.fmu for c in p.components}.items()):
            _unpack(z, fmu, f"resources/{folder}")
        stamp(z, target)


def export_fmu(system: System, path: Path, say: Callable[[str], None] = print) -> ExportedFmu:
    """Write ``system`` as the system FMU ``path`` (see the module docstring)."""
    path = checked_output(path, ".fmu", "the FMU")
    step, parameters = resolved_parameters(system)
    warnings = feedthrough_warnings(system, parameters)
    p = plan(system, step, parameters)
    with temporary("system-fmu") as tmp:
        binary = _binary(tmp, path)
        write_atomically(path, lambda target: _write(target, p, binary))
    for warning in warnings:
        say(f"warning: {warning}")
    outputs = tuple(f"{i}.{v}" for i, v in system.record)
    return ExportedFmu(path, step, p.stop_time, outputs,
                       sum(len(inst.type.parameters) for inst in system.instances.values()), tuple(warnings),
                       len(system.instances))
