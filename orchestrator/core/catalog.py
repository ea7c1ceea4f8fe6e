"""The component types the orchestrator can use, read from the FMUs' model descriptions.

The orchestrator knows components only through their FMUs: variables by name, causality, type
and unit; TLM ports from the naming convention (DESIGN section 2: a port ``X`` is C-type if
``X.c`` and ``X.Zc`` are outputs and ``X.p``, ``X.q`` inputs, Q-type the other way round);
direct feed-through from ``ModelStructure/Outputs``. Two further conventions make a component
take part in choosing the step:

- a parameter ``time_step`` [s]: the component runs at a fixed step; the orchestrator sets it to
  the master's step and checks the calculated parameter ``communication_step``;
- a calculated parameter ``wave_travel_time`` [s] with an integer parameter ``sections``: a line,
  whose section count follows from the step (``step: auto``, DESIGN section 3).

A unit-generic component (a source, a controller) declares the unit of each such variable as a
template in terms of the signal unit ``M`` in its model description's vendor annotation
(:data:`TOOL`): ``<Tool name="servo-line"><UnitTemplates><Template variable="Kp" unit="A/M"/>``.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

from .units import Unit

TOOL = "servo-line"
"""The tool name of our FMUs' vendor annotation."""

PORT_VARIABLES = ("p", "q", "c", "Zc")


@dataclass(frozen=True)
class Variable:
    """One FMU variable as the orchestrator sees it."""

    name: str
    causality: str
    type: str
    unit: Unit | None
    start: object
    description: str
    minimum: float | None = None
    maximum: float | None = None
    """The bounds the model description declares (``min``, ``max``), if any."""


@dataclass(frozen=True)
class ComponentType:
    """A component type: one FMU and what its model description says."""

    name: str
    fmu: Path
    description: str
    variables: dict[str, Variable]
    ports: dict[str, str]
    feedthrough: dict[str, tuple[str, ...]]
    unit_templates: dict[str, str] = field(default_factory=dict)
    """Variable name -> its unit in terms of the signal unit M (``"A/M"``), from the vendor annotation."""

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.variables.values() if v.causality == causality]

    @property
    def parameters(self) -> list[str]:
        return self.names("parameter")

    @property
    def inputs(self) -> list[str]:
        return self.names("input")

    @property
    def outputs(self) -> list[str]:
        return self.names("output")

    @property
    def calculated(self) -> list[str]:
        return self.names("calculatedParameter")

    def max_of(self, name: str, default: float) -> float:
        """The declared maximum of variable ``name``, or ``default``."""
        v = self.variables.get(name)
        return v.maximum if v is not None and v.maximum is not None else default

    def port_of(self, name: str) -> str | None:
        """The TLM port a variable belongs to (``"A.p"`` -> ``"A"``), or ``None``."""
        port, _, var = name.rpartition(".")
        return port if port in self.ports and var in PORT_VARIABLES else None

    @property
    def signal_inputs(self) -> list[str]:
        return [n for n in self.inputs if self.port_of(n) is None]

    @property
    def signal_outputs(self) -> list[str]:
        return [n for n in self.outputs if self.port_of(n) is None]

    @property
    def fixed_step(self) -> bool:
        """Runs at a step set by the parameter ``time_step`` (a line or a volume)."""
        return "time_step" in self.parameters and "communication_step" in self.calculated

    @property
    def is_line(self) -> bool:
        """Chooses its section count from the step."""
        return self.fixed_step and "wave_travel_time" in self.calculated and "sections" in self.parameters

    @property
    def unit_generic(self) -> bool:
        """A source with no unit of its own (its outputs all have unit "1" and it has no ports):
        its "1"-unit parameters and outputs take the unit of the inputs it drives."""
        outs = [self.variables[n] for n in self.outputs]
        return not self.ports and bool(outs) and all(v.unit is not None and v.unit.name == "1" for v in outs)

    def unit_template(self, name: str) -> str | None:
        """The unit, in terms of the signal unit ``M``, of a "1"-unit variable of a generic
        component, as its model description's vendor annotation declares it."""
        v = self.variables[name]
        if v.unit is None or v.unit.name != "1":
            return None
        return self.unit_templates.get(name)


@dataclass
class Catalog:
    """Every component type found in a folder of FMUs, by model name."""

    folder: Path
    types: dict[str, ComponentType] = field(default_factory=dict)

    @classmethod
    def from_folder(cls, folder: Path) -> "Catalog":
        catalog = cls(Path(folder))
        for fmu in sorted(Path(folder).glob("*.fmu")):
            t = read_component_type(fmu)
            catalog.types[t.name] = t
        return catalog

    def __contains__(self, name: str) -> bool:
        return name in self.types

    def __getitem__(self, name: str) -> ComponentType:
        return self.types[name]


def read_component_type(fmu: Path) -> ComponentType:
    """Read one FMU's model description into a :class:`ComponentType`."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    units = {}
    for u in md.unitDefinitions:
        b = u.baseUnit
        exps = tuple((name, int(getattr(b, name) or 0)) for name in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                     if b is not None and getattr(b, name))
        units[u.name] = Unit(u.name, exps, float(b.factor) if b is not None and b.factor else 1.0)
    variables = {}
    for v in md.modelVariables:
        unit = units.get(v.unit) if v.unit else None
        if v.unit and unit is None:
            unit = Unit(v.unit)
        start = v.start
        if v.type == "Real" and start is not None:
            start = float(start)
        elif v.type == "Integer" and start is not None:
            start = int(start)
        bounds = [float(b) if b is not None else None for b in (v.min, v.max)]
        variables[v.name] = Variable(v.name, v.causality, v.type, unit, start, v.description or "", *bounds)
    ports = {}
    for name in variables:
        port, _, var = name.rpartition(".")
        if not port or var != "c":
            continue
        names = [f"{port}.{x}" for x in PORT_VARIABLES]
        if not all(n in variables for n in names):
            continue
        caus = {x: variables[f"{port}.{x}"].causality for x in PORT_VARIABLES}
        if caus == {"p": "input", "q": "input", "c": "output", "Zc": "output"}:
            ports[port] = "C"
        elif caus == {"p": "output", "q": "output", "c": "input", "Zc": "input"}:
            ports[port] = "Q"
    inputs = [n for n, v in variables.items() if v.causality == "input"]
    feedthrough = {}
    for unknown in md.outputs:
        deps = unknown.dependencies
        feedthrough[unknown.variable.name] = tuple(inputs) if deps is None else tuple(
            d.name for d in deps if d.causality == "input")
    return ComponentType(md.modelName, Path(fmu), md.description or "", variables, ports, feedthrough,
                         read_unit_templates(fmu))


def read_unit_templates(fmu: Path) -> dict[str, str]:
    """The unit templates of an FMU's vendor annotation (:data:`TOOL`); none for another tool's FMU."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return {}
    templates = {}
    for tool in root.findall("VendorAnnotations/Tool"):
        if tool.get("name") == TOOL:
            for t in tool.findall("UnitTemplates/Template"):
                if t.get("variable") and t.get("unit"):
                    templates[t.get("variable")] = t.get("unit")
    return templates
