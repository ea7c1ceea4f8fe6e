"""The system FMU's two descriptions of one system, from one :class:`Plan`: the
``modelDescription.xml`` a host reads, and the configuration the system FMU's binary
(``fmus/native/system_fmi2.c``, whose header comment gives the format) reads,
``resources/servo-line-system.txt``.

The plan takes the component FMUs' value references from their model descriptions (FMPy's
reader), the parameters' start values as ``orchestrate run`` sets them, and the connections in
the master's initialisation order (C-type components first, then each component after those
that feed it), which is the order the binary carries them over in at the end of initialisation.
"""

from __future__ import annotations

import math
import uuid
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from xml.etree import ElementTree as ET

from ..core.courant import step_count
from ..core.master import initialisation_order
from ..core.output import TOOL
from ..core.system import System
from .ssp import literal

IDENTIFIER = "servo_line_system"
"""The system FMU's model identifier: its binary is ``binaries/linux64/servo_line_system.so``."""
CONFIGURATION = "servo-line-system.txt"
FORMAT = "servo-line-system 1"
HOST_INTERVALS = 500
"""The default experiment is a whole multiple of this many fixed steps, so that a host that cuts it
into 500 intervals (fmuCheck's default; OpenModelica's and Dymola's too) steps at whole steps."""
LOG_CATEGORIES = {"logStatusWarning": "fmi2Warning messages", "logStatusDiscard": "fmi2Discard messages",
                  "logStatusError": "fmi2Error messages", "logStatusFatal": "fmi2Fatal messages",
                  "logAll": "every message"}


@dataclass(frozen=True)
class Component:
    """One nested FMU instance: its name, the FMU's model identifier and GUID, and the folder under
    ``resources/`` its FMU is unpacked in (one per FMU type, shared by its instances)."""

    name: str
    identifier: str
    guid: str
    folder: str
    fmu: Path


@dataclass(frozen=True)
class Exposed:
    """A variable of the system FMU (value reference ``vr``) that is ``source`` of ``component``."""

    name: str
    vr: int
    causality: str
    """``output`` or ``parameter``."""
    component: str
    source: object
    """The nested variable (FMPy's ``ModelVariable``)."""
    start: str | None = None


@dataclass(frozen=True)
class Carried:
    """A connection: the value of ``src`` (component, value reference) set on ``dst``."""

    fmi_type: str
    src: tuple[str, int]
    dst: tuple[str, int]


@dataclass(frozen=True)
class Plan:
    name: str
    description: str
    guid: str
    step: float
    start_time: float
    steps: int
    """The default experiment's length in fixed steps."""
    components: tuple[Component, ...]
    variables: tuple[Exposed, ...]
    connections: tuple[Carried, ...]
    units: dict
    """Unit name -> its definition (FMPy's ``Unit``), for every unit a variable uses."""
    types: dict
    """Type name -> its definition (FMPy's ``SimpleType``) for every declared type a variable uses."""
    categories: dict
    """Log category -> its description: :data:`LOG_CATEGORIES` and the components' own."""

    @property
    def stop_time(self) -> float:
        """The default experiment's end [s]."""
        return self.start_time + self.steps * self.step


def experiment_steps(system: System, step: float) -> int:
    """The default experiment's whole number of steps: the scenario's duration at least, rounded up
    to a multiple of :data:`HOST_INTERVALS`."""
    return math.ceil(step_count(system, step) / HOST_INTERVALS) * HOST_INTERVALS


def plan(system: System, step: float, parameters: dict[str, dict]) -> Plan:
    """The system FMU of ``system`` stepped at ``step``, its parameters' start values ``parameters``
    (SI, as ``orchestrate run`` sets them)."""
    from fmpy import read_model_description

    descriptions = {name: read_model_description(str(inst.type.fmu)) for name, inst in system.instances.items()}
    components = tuple(Component(name, md.coSimulation.modelIdentifier, md.guid, system.instances[name].type.name,
                                 Path(system.instances[name].type.fmu)) for name, md in descriptions.items())
    variables = {name: {v.name: v for v in md.modelVariables} for name, md in descriptions.items()}
    exposed = [(f"{i}.{v}", "output", i, variables[i][v], None) for i, v in system.record]
    exposed += [(f"{name}.{p}", "parameter", name, variables[name][p],
                 literal(variables[name][p].type, _number(inst.type.variables[p], parameters[name][p])))
                for name, inst in system.instances.items() for p in inst.type.parameters]
    exposed = tuple(Exposed(name, vr, causality, component, source, start)
                    for vr, (name, causality, component, source, start) in enumerate(exposed, start=1))
    order = {name: k for k, name in enumerate(initialisation_order(system))}
    connections = tuple(Carried(variables[link.src[0]][link.src[1]].type,
                                (link.src[0], variables[link.src[0]][link.src[1]].valueReference),
                                (link.dst[0], variables[link.dst[0]][link.dst[1]].valueReference))
                        for link in sorted(system.links, key=lambda link: order[link.src[0]]))
    units = {v.source.unit: next((u for u in descriptions[v.component].unitDefinitions if u.name == v.source.unit),
                                 None) for v in exposed if v.source.unit}
    categories = dict(LOG_CATEGORIES)
    for md in descriptions.values():
        categories.update({c.name: c.description for c in md.logCategories if c.name not in categories})
    return Plan(system.scenario.path.stem, system.scenario.description or system.scenario.path.stem,
                "{" + str(uuid.uuid4()) + "}", step, system.start_time, experiment_steps(system, step), components,
                exposed, connections, dict(sorted(units.items())), declared_types(exposed), categories)


def _number(variable, value):
    """A parameter's value as the FMU takes it: a choice's name as its number (the catalog's
    ``items``), anything else as it is."""
    return variable.items[value] if variable.items else value


def declared_types(variables) -> dict:
    """The declared types of the variables among ``variables`` that have one, by name.

    The components' choice parameters are Integers of a declared type (``SignalSource.kind``:
    ``min`` 1, ``max`` n, the numbering in its description); another tool's FMU may have an
    Enumeration's. The system FMU declares the nested ``SimpleType`` as its own, so that a host
    sees the same. Two FMU types that declare one name differently are refused (the system FMU
    would need to rename one)."""
    types = {}
    for v in variables:
        declared = v.source.declaredType
        if declared is None:
            continue
        if declared.name in types and _simple_type(types[declared.name]) != _simple_type(declared):
            raise ValueError(f"{v.name}: its type {declared.name} is declared differently by another component")
        types[declared.name] = declared
    return types


def _simple_type(declared) -> bytes:
    """A ``SimpleType`` (FMPy's: an Integer's bounds, an Enumeration's items) as its XML element's text."""
    element = ET.Element("SimpleType", _attributes(name=declared.name, description=declared.description))
    typed = ET.SubElement(element, declared.type, _attributes(quantity=declared.quantity, min=declared.min,
                                                               max=declared.max))
    for item in declared.items:
        ET.SubElement(typed, "Item", _attributes(name=item.name, value=item.value, description=item.description))
    return ET.tostring(element)


def _attributes(**values) -> dict[str, str]:
    """XML attributes: the values given, as text, but those that are ``None``."""
    return {k: str(v) for k, v in values.items() if v is not None}


def _variable(parent: ET.Element, v: Exposed) -> None:
    """``v``'s ``ScalarVariable``: the nested variable's type, unit, bounds and description."""
    variability = "fixed" if v.causality == "parameter" else "continuous" if v.source.type == "Real" else "discrete"
    attributes = {"name": v.name, "valueReference": str(v.vr), "causality": v.causality, "variability": variability}
    if v.source.description:
        attributes["description"] = v.source.description
    scalar = ET.SubElement(parent, "ScalarVariable", attributes)
    declared = v.source.declaredType.name if v.source.declaredType else None
    ET.SubElement(scalar, v.source.type, _attributes(declaredType=declared, unit=v.source.unit, min=v.source.min,
                                                     max=v.source.max, start=v.start))


def _unit(parent: ET.Element, name: str, unit) -> None:
    """A ``Unit`` as a component defines it (FMPy's ``Unit``; ``None``: it names the unit only)."""
    element = ET.SubElement(parent, "Unit", {"name": name})
    base = unit.baseUnit if unit is not None else None
    if base is None:
        return
    exponents = {k: str(getattr(base, k)) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad") if getattr(base, k)}
    if float(base.factor) != 1.0:
        exponents["factor"] = repr(float(base.factor))
    if float(base.offset) != 0.0:
        exponents["offset"] = repr(float(base.offset))
    ET.SubElement(element, "BaseUnit", exponents)


def model_description(p: Plan) -> bytes:
    """The system FMU's ``modelDescription.xml``: a co-simulation FMU with a fixed step, no inputs
    and no FMU state; ``time``, the outputs, the parameters."""
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": p.name, "guid": p.guid, "description": p.description,
        "generationTool": f"{TOOL} export-fmu", "variableNamingConvention": "structured",
        "generationDateAndTime": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "numberOfEventIndicators": "0"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": IDENTIFIER, "needsExecutionTool": "false", "canHandleVariableCommunicationStepSize": "false",
        "canInterpolateInputs": "false", "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false", "providesDirectionalDerivative": "false"})
    if p.units:
        units = ET.SubElement(root, "UnitDefinitions")
        for name, unit in p.units.items():
            _unit(units, name, unit)
    if p.types:
        types = ET.SubElement(root, "TypeDefinitions")
        for declared in p.types.values():
            types.append(ET.fromstring(_simple_type(declared)))
    categories = ET.SubElement(root, "LogCategories")
    for name, description in p.categories.items():
        ET.SubElement(categories, "Category", _attributes(name=name, description=description))
    ET.SubElement(root, "DefaultExperiment", {"startTime": repr(p.start_time), "stopTime": repr(p.stop_time),
                                              "stepSize": repr(p.step)})
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(ET.SubElement(variables, "ScalarVariable", {
        "name": "time", "valueReference": "0", "causality": "independent", "variability": "continuous",
        "description": "simulation time"}), "Real", {"unit": "s"} if "s" in p.units else {})
    for v in p.variables:
        _variable(variables, v)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in p.variables if v.causality == "output"]
    if outputs:  # no inputs: the outputs depend on none; at initialisation on every parameter
        listed = ET.SubElement(structure, "Outputs")
        for v in outputs:
            ET.SubElement(listed, "Unknown", {"index": str(v.vr + 1), "dependencies": ""})
        initial = ET.SubElement(structure, "InitialUnknowns")
        for v in outputs:
            ET.SubElement(initial, "Unknown", {"index": str(v.vr + 1)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def escaped(text: str) -> str:
    """A word of the configuration: every byte outside printable ASCII, and ``%``, as ``%XX``."""
    return "".join(chr(b) if 0x20 < b < 0x7F and b != 0x25 else f"%{b:02X}" for b in str(text).encode("utf-8"))


def configuration(p: Plan) -> str:
    """``resources/servo-line-system.txt``: the plan as the binary reads it."""
    lines = [FORMAT, f"# {p.name}: the system FMU's configuration, written by {TOOL} export-fmu; the format is in "
                     "fmus/native/system_fmi2.c", f"guid {escaped(p.guid)}", f"step {p.step!r}"]
    lines += [f"component {escaped(c.name)} {escaped(c.identifier)} {escaped(c.guid)} {escaped(c.folder)}"
              for c in p.components]
    lines += [f"variable {v.vr} {v.source.type} {v.causality} {escaped(v.component)} {v.source.valueReference} "
              f"{escaped(v.name)}" + ("" if v.start is None else f" ={escaped(v.start)}") for v in p.variables]
    lines += [f"connection {c.fmi_type} {escaped(c.src[0])} {c.src[1]} {escaped(c.dst[0])} {c.dst[1]}"
              for c in p.connections]
    return "\n".join(lines) + "\n"
