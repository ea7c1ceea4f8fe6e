"""``orchestrate export-ssp``: a scenario as an SSP 1.0 package other masters can run.

    orchestrate export-ssp SCENARIO -o FILE.ssp [--set INSTANCE.PARAM=VALUE ...]

The package is the system and nothing else (recording and analyses stay in the orchestrator):

- ``SystemStructure.ssd``: one ``Component`` per instance, its FMU under ``resources/``; every
  parameter resolved as ``orchestrate run`` sets it (SI, the sections and ``time_step`` the step
  choice gave the lines) as an inline ``ParameterBinding``, every component's in a
  ``ParameterSet`` named after the scenario (a master that applies sets by name applies the
  whole scenario with that one name); a ``Connector`` for every variable a
  connection uses and every recorded output; every port connection as the plain variable
  connections of DESIGN section 2 (``X.p``, ``X.q`` from the Q-type side, ``X.c``, ``X.Zc``
  back, no sign change); the ``DefaultExperiment`` with start and stop time, and the step, which
  SSP 1.0 has no element for, in the Open Simulation Platform's annotation
  (``osp:FixedStepAlgorithm baseStepSize``) that libcosim reads, and in OpenModelica's
  (``oms:FixedStepMaster stepSize`` on the system) that OMSimulator reads. ``export.json`` beside the
  ``.ssd`` says the same for a master that reads neither (FMPy's SSP master takes the step and
  the parameters as arguments).
- ``resources/<Type>.fmu``: each FMU the system uses, once.

A master that exchanges values in one Jacobi stage per step reproduces ``orchestrate run``
exactly when no output feeds through from an input at the same instant; a one-section line and
a volume do, so a system with one is exported with a warning (another master adds one step of
delay on that path).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree as ET

from ..core.courant import step_count
from ..core.master import prepare
from ..core.output import TOOL
from ..core.system import System
from .files import checked_output, stamp, write_atomically

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OMS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
NAMESPACES = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP, "oms": OMS}
SSD_NAME = "SystemStructure.ssd"
INFO_NAME = "export.json"

# libcosim and OMSimulator read the SSD with parsers that match these prefixes literally
# ("ssd:System", "oms:FixedStepMaster").
for _prefix, _uri in NAMESPACES.items():
    ET.register_namespace(_prefix, _uri)

_SSV_TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String"}
"""The SSV element of each FMI type's value (a choice parameter is an Integer: its number)."""


@dataclass(frozen=True)
class Exported:
    """What an export wrote."""

    path: Path
    step: float
    stop_time: float
    """The exported stop time: the end of the last whole step (:func:`stop_time`)."""
    components: dict[str, str]
    """Instance -> FMU type."""
    connections: int
    warnings: tuple[str, ...]

    steps: int = 0
    """The whole steps to :attr:`stop_time` (the end of the last one, at or after the scenario's)."""

    def summary(self) -> str:
        """What was written, on one line, for people."""
        return (f"{len(self.components)} components, {self.connections} connections, step {self.step:.9g} s "
                f"(libcosim, which truncates to whole ns: {int(self.step * 1e9)} ns), stop time "
                f"{self.stop_time:.9g} s ({self.steps} steps; OMSimulator: --stopTime={self.stop_time!r}) "
                f"-> {self.path}")


def _tag(prefix: str, name: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{name}"


def _number(value: float) -> str:
    """A double as text that reads back to the same double."""
    return repr(float(value))


def literal(fmi_type: str, value) -> str:
    """A parameter value as the text of an XML start value or SSV value of ``fmi_type``."""
    if fmi_type == "Real":
        return _number(value)
    if fmi_type in ("Integer", "Enumeration"):
        return str(int(value))
    if fmi_type == "Boolean":
        return "true" if value else "false"
    return str(value)


def resolved_parameters(system: System) -> tuple[float, dict[str, dict]]:
    """The master's step and every instance's parameters (SI) as ``orchestrate run`` sets them.

    The set-up runs in-process (the models the FMUs wrap, with the same checks), so a scenario
    the FMUs would reject fails here with the same located errors.
    """
    from ..core.runner import backend

    prepared = prepare(system, backend("in-process"))
    try:
        return prepared.step, {name: dict(values) for name, values in prepared.parameters.items()}
    finally:
        prepared.close()


def feedthrough_warnings(system: System, parameters: dict[str, dict]) -> list[str]:
    """What a master with one exchange per step does differently: components that pass waves
    from one port to the other at the same instant (a one-section line, a volume)."""
    through = [name for name, inst in system.instances.items() if any(inst.type.feedthrough.values())
               and not (inst.type.is_line and parameters[name].get("sections", 1) > 1)]
    if not through:
        return []
    return [f"{', '.join(through)} feed{'s' if len(through) == 1 else ''} waves through from its other port at "
            f"the same instant (a one-section line or a volume); a master with one exchange per step delays them "
            f"by one step, so its results will differ from orchestrate run"]


def stop_time(system: System, step: float) -> float:
    """The end of the last whole step [s] (as ``orchestrate run`` takes them): the exported stop
    time, so that a master that steps to it takes whole steps only."""
    return system.start_time + step_count(system, step) * step


def system_structure(system: System, step: float, parameters: dict[str, dict]) -> ET.Element:
    """The ``SystemStructureDescription`` element of ``system``."""
    root = ET.Element(_tag("ssd", "SystemStructureDescription"),
                      {"name": system.scenario.path.stem, "version": "1.0"})
    description = system.scenario.description or system.scenario.path.stem
    node = ET.SubElement(root, _tag("ssd", "System"), {"name": system.scenario.path.stem, "description": description})
    elements = ET.SubElement(node, _tag("ssd", "Elements"))
    used: dict[str, set[str]] = {name: set() for name in system.instances}
    for link in system.links:
        used[link.src[0]].add(link.src[1])
        used[link.dst[0]].add(link.dst[1])
    for name, variable in system.record:
        if name in system.instances:
            used[name].add(variable)

    for name, inst in system.instances.items():
        _component(elements, name, inst, used[name], parameters[name], system.scenario.path.stem)

    connections = ET.SubElement(node, _tag("ssd", "Connections"))
    for link in system.links:
        ET.SubElement(connections, _tag("ssd", "Connection"),
                      {"startElement": link.src[0], "startConnector": link.src[1],
                       "endElement": link.dst[0], "endConnector": link.dst[1]})
    _fixed_step_master(node, step)

    _units(root, system)
    experiment = ET.SubElement(root, _tag("ssd", "DefaultExperiment"),
                               {"startTime": _number(system.start_time), "stopTime": _number(stop_time(system, step))})
    annotations = ET.SubElement(experiment, _tag("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _tag("ssc", "Annotation"), {"type": "com.opensimulationplatform"})
    algorithm = ET.SubElement(annotation, _tag("osp", "Algorithm"))
    ET.SubElement(algorithm, _tag("osp", "FixedStepAlgorithm"), {"baseStepSize": _number(step)})
    return root


def _fixed_step_master(system_node: ET.Element, step: float) -> None:
    """OpenModelica's annotation of the system that OMSimulator reads for its type and step: a
    weakly coupled system stepped by its fixed-step master (``oms:FixedStepMaster``) at ``step``."""
    annotations = ET.SubElement(system_node, _tag("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, _tag("ssc", "Annotation"), {"type": "org.openmodelica"})
    information = ET.SubElement(ET.SubElement(annotation, _tag("oms", "Annotations")),
                                _tag("oms", "SimulationInformation"))
    ET.SubElement(information, _tag("oms", "FixedStepMaster"),
                  {"description": "oms-ma", "stepSize": _number(step), "absoluteTolerance": "0.0001",
                   "relativeTolerance": "0.0001"})


def _component(elements: ET.Element, name: str, inst, used: set[str], parameters: dict, set_name: str) -> None:
    """An instance's ``Component``: its connected or recorded signals and its parameter values, in
    the ``ParameterSet`` named ``set_name`` (the scenario's, the same in every component)."""
    component = ET.SubElement(elements, _tag("ssd", "Component"),
                              {"name": name, "type": "application/x-fmu-sharedlibrary",
                               "source": f"resources/{inst.type.fmu.name}"})
    connectors = ET.SubElement(component, _tag("ssd", "Connectors"))
    for vname, var in inst.type.variables.items():  # model-description order
        if vname not in used or var.causality not in ("input", "output"):
            continue
        connector = ET.SubElement(connectors, _tag("ssd", "Connector"), {"name": vname, "kind": var.causality})
        # A unit-generic variable ("1" in the FMU, [M] in its template: a source's y, a
        # controller's measurement) has the unit of what it is connected to, which an SSD cannot
        # give it: its connector declares none, and a master that checks units (OMSimulator)
        # takes it as it takes a variable without one, not as "1" against "A".
        generic = inst.type.unit_template(vname) is not None
        attributes = {"unit": var.unit.name} if var.type == "Real" and var.unit is not None and not generic else {}
        ET.SubElement(connector, _tag("ssc", var.type), attributes)
    bindings = ET.SubElement(component, _tag("ssd", "ParameterBindings"))
    binding = ET.SubElement(bindings, _tag("ssd", "ParameterBinding"))
    values = ET.SubElement(binding, _tag("ssd", "ParameterValues"))
    parameter_set = ET.SubElement(values, _tag("ssv", "ParameterSet"), {"version": "1.0", "name": set_name})
    listed = ET.SubElement(parameter_set, _tag("ssv", "Parameters"))
    for pname in inst.type.parameters:
        var, value = inst.type.variables[pname], parameters[pname]
        parameter = ET.SubElement(listed, _tag("ssv", "Parameter"), {"name": pname})
        kind = _SSV_TYPES[var.type]
        attributes = {"value": literal(var.type, var.items[value] if var.items else value)}
        if kind == "Real" and var.unit is not None:
            attributes["unit"] = var.unit.name
        ET.SubElement(parameter, _tag("ssv", kind), attributes)


def _units(root: ET.Element, system: System) -> None:
    """The ``Units`` of every Real variable of the system's types, by SI base units."""
    units = sorted({v.unit for inst in system.instances.values() for v in inst.type.variables.values()
                    if v.type == "Real" and v.unit is not None}, key=lambda u: u.name)
    if units:
        definitions = ET.SubElement(root, _tag("ssd", "Units"))
        for unit in units:
            element = ET.SubElement(definitions, _tag("ssc", "Unit"), {"name": unit.name})
            base = {k: str(e) for k, e in unit.exponents if e}
            if unit.factor != 1.0:
                base["factor"] = _number(unit.factor)
            ET.SubElement(element, _tag("ssc", "BaseUnit"), base)


def export_ssp(system: System, path: Path, say: Callable[[str], None] = print) -> Exported:
    """Write ``system`` as the SSP package ``path`` (see the module docstring)."""
    path = checked_output(path, ".ssp", "the package")
    step, parameters = resolved_parameters(system)
    warnings = feedthrough_warnings(system, parameters)
    root = system_structure(system, step, parameters)
    ET.indent(root)
    info = {"tool": TOOL, "scenario": str(system.scenario.path), "overrides": list(system.scenario.overrides),
            "start_time": system.start_time, "stop_time": system.stop_time, "step": step,
            "steps": step_count(system, step), "exported_stop_time": stop_time(system, step),
            "parameters": parameters, "warnings": warnings}

    def write(target: Path) -> None:
        with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD_NAME, ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            z.writestr(INFO_NAME, json.dumps(info, indent=2) + "\n")
            for fmu in sorted({inst.type.fmu for inst in system.instances.values()}):
                z.write(fmu, f"resources/{fmu.name}")
            stamp(z, target)

    write_atomically(path, write)
    for warning in warnings:
        say(f"warning: {warning}")
    return Exported(path, step, stop_time(system, step), {n: i.type.name for n, i in system.instances.items()},
                    len(system.links), tuple(warnings), step_count(system, step))
