"""``orchestrate export-fmu``: a scenario's system as one FMU (FMPy's container FMU).

    orchestrate export-fmu SCENARIO -o FILE.fmu [--set INSTANCE.PARAM=VALUE ...]

For tools that cannot wire TLM ports by hand: FMPy's container FMU (``fmpy.container_fmu``,
a compiled FMI 2.0 co-simulation FMU that runs nested FMUs) holds every component FMU, the
connections, and the master's step as its fixed internal step. At each internal step it steps
every component from the values set at the previous communication point and only then carries
the outputs over: the Jacobi exchange of :mod:`orchestrator.core.master`, exact with TLM coupling.
When initialisation ends it carries the values over once, in the order given: the connections
are listed in the master's initialisation order (C-type components first, then each component
after those that feed it), so each component's start outputs are read after its inputs were
set, as the master does.

The container's variables: ``time``, every recorded variable of the scenario as an output
(``cylinder.v``), and every parameter of every component as a parameter (``line_a.length``)
whose start value is the one ``orchestrate run`` sets (SI; the lines' sections and step as the
step choice gave them). A host steps it at any multiple of the step (the container refuses
others).

The container cannot feed an output through within a step: a system with a one-section line or
a volume (whose waves pass from one port to the other at the same instant) is exported with a
warning, as for SSP (:mod:`orchestrator.exports.ssp`).
"""

from __future__ import annotations

import copy
import math
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..core.master import initialisation_order
from ..core.output import temporary
from ..core.system import System
from .files import checked_output, stamp, write_atomically
from .ssp import feedthrough_warnings, literal, resolved_parameters

_CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32"}
"""FMI 2 type -> the container's name for it (connections)."""


@dataclass(frozen=True)
class ExportedFmu:
    path: Path
    step: float
    stop_time: float
    outputs: tuple[str, ...]
    parameters: int
    warnings: tuple[str, ...]
    components: int = 0

    def summary(self) -> str:
        """What was written, on one line, for people."""
        return (f"{self.components} components in one FMU, fixed step {self.step:.9g} s (step it at a multiple), "
                f"outputs {', '.join(self.outputs)}, {self.parameters} parameters -> {self.path}")


def _model_description(system: System, step: float):
    """The container's model description without its variables: a fixed step, and a default
    experiment that ends on a whole number of steps."""
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription

    md = ModelDescription(fmiVersion="2.0", modelName=system.scenario.path.stem,
                          description=system.scenario.description or system.scenario.path.stem)
    md.guid = md.instantiationToken = "{" + str(uuid.uuid4()) + "}"
    # It steps at multiples of its internal step only: a fixed communication step, as hosts see it;
    # its default experiment ends on a whole number of steps (a host's last step is a whole one).
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=step,
                                   canHandleVariableCommunicationStepSize=False)
    steps = max(1, math.ceil((system.stop_time - system.start_time) / step - 1e-9))
    md.defaultExperiment = DefaultExperiment(startTime=str(system.start_time),
                                             stopTime=repr(system.start_time + steps * step), stepSize=repr(step))
    return md


def _container_configuration(system: System, step: float, parameters: dict[str, dict]):
    from fmpy import read_model_description
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import BaseUnit, ModelVariable, Unit, Unknown

    descriptions = {name: read_model_description(str(inst.type.fmu)) for name, inst in system.instances.items()}
    components = {name: Component(name=name, filename=Path(inst.type.fmu), modelDescription=descriptions[name])
                  for name, inst in system.instances.items()}
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in descriptions.items()}

    md = _model_description(system, step)
    md.modelVariables.append(ModelVariable(name="time", valueReference=0, type="Real", causality="independent",
                                           variability="continuous", description="simulation time [s]"))
    units: dict[str, Unit] = {}
    mappings = {}

    def add(name: str, causality: str, variability: str, instance: str, source, start=None):
        variable = ModelVariable(name=name, valueReference=len(md.modelVariables), type=source.type,
                                 causality=causality, variability=variability, description=source.description)
        variable.unit = source.unit
        if start is not None:
            variable.start = start
        if source.unit and source.unit not in units:
            base = next((u.baseUnit for u in descriptions[instance].unitDefinitions if u.name == source.unit), None)
            units[source.unit] = Unit(name=source.unit, baseUnit=base or BaseUnit())
        md.modelVariables.append(variable)
        mappings[variable] = [(components[instance], source)]

    for instance, vname in system.record:
        add(f"{instance}.{vname}", "output", "continuous", instance, variables[instance][vname])
    for name, inst in system.instances.items():
        for pname in inst.type.parameters:
            source, value, items = variables[name][pname], parameters[name][pname], inst.type.variables[pname].items
            start = literal(source.type, items[value] if items else value)  # a choice as its number
            add(f"{name}.{pname}", "parameter", "fixed", name, source, start=start)
    md.unitDefinitions = sorted(units.values(), key=lambda u: u.name)
    # The container has no inputs, so its outputs depend on none.
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    md.outputs = [Unknown(variable=v, dependencies=[]) for v in outputs]
    md.initialUnknowns = [Unknown(variable=v) for v in outputs]

    # FMPy 0.3.32 writes a connection's type as the FMI 2 one ("Real"), which its container
    # refuses ("expected Float64"): the connected variables go in with the container's names.
    def connector(instance: str, vname: str):
        variable = copy.copy(variables[instance][vname])
        variable.type = _CONTAINER_TYPES.get(variable.type, variable.type)
        return variable

    order = {name: k for k, name in enumerate(initialisation_order(system))}
    links = sorted(system.links, key=lambda link: order[link.src[0]])
    connections = [Connection(startElement=components[link.src[0]], startConnectors=[connector(*link.src)],
                              endElement=components[link.dst[0]], endConnectors=[connector(*link.dst)])
                   for link in links]
    return Configuration(parallelDoStep=False, modelDescription=md, components=list(components.values()),
                         connections=connections, variableMappings=mappings)


def export_fmu(system: System, path: Path, say: Callable[[str], None] = print) -> ExportedFmu:
    """Write ``system`` as the container FMU ``path`` (see the module docstring)."""
    from fmpy.container_fmu.cli import create_container_fmu

    path = checked_output(path, ".fmu", "the FMU")
    step, parameters = resolved_parameters(system)
    warnings = feedthrough_warnings(system, parameters)
    configuration = _container_configuration(system, step, parameters)

    def write(target: Path) -> None:
        with temporary("container") as tmp:
            made, unzipped = tmp / "made.fmu", tmp / "unzipped"
            unzipped.mkdir()  # create_container_fmu empties it first
            create_container_fmu(configuration, unzipped, made)
            # FMPy 0.3.32 zips its folder into a file inside that folder, so the FMU holds a stray
            # partial copy of itself, "Container.zip": left out.
            with zipfile.ZipFile(made) as source, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as written:
                for item in source.infolist():
                    if item.filename != "Container.zip":
                        written.writestr(item, source.read(item))
                stamp(written, target)

    write_atomically(path, write)
    for warning in warnings:
        say(f"warning: {warning}")
    outputs = tuple(f"{i}.{v}" for i, v in system.record)
    return ExportedFmu(path, step, system.stop_time, outputs,
                       sum(len(inst.type.parameters) for inst in system.instances.values()), tuple(warnings),
                       len(system.instances))
