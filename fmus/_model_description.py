"""What pythonfmu leaves out of a slave's model description, written in: units, bounds, unit
templates, the model structure (see :mod:`fmus._component`).

- every real variable's unit, with ``UnitDefinitions`` by SI base units (:data:`UNITS`);
- each parameter's bounds as ``min``/``max`` where its rule has inclusive ones;
- the unit templates as a vendor annotation, ``<Tool name="servo-line"><Metadata><UnitTemplates>`` with a
  ``<Template variable="Kp" unit="A/M"/>`` each: a model declares one by starting a variable's
  description with it in brackets (``"[A/M] proportional gain Kp"``), M being the unit of the
  measurement the controller or source is connected to;
- ``ModelStructure``: the outputs with their dependencies (only the declared feed-through) and
  the ``InitialUnknowns``;
- each choice parameter (a rule of names, :func:`models.parameters.one_of`) as an FMI Integer,
  its names numbered from 1 in the rule's order: the variable's ``declaredType`` is the
  ``SimpleType`` ``<model>.<parameter>`` (``min`` 1, ``max`` n, the numbering in its
  description), and the vendor annotation lists the names, ``<Metadata><Choices><Choice variable="kind">``
  with an ``<Item name="step" value="2"/>`` each, for hosts that read it (the orchestrator sets
  a scenario's name as its number). Not an FMI Enumeration, which would be the natural type:
  libcosim ignores Enumeration variables ("FMI 2.0 Enumeration variable type not supported"), so
  no SSP could set one there, and OMSimulator 3.0 sets no String parameter from an SSP.
"""

from __future__ import annotations

import re
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Fmi2Causality

TOOL = "servo-line"
"""The tool name of the model description's vendor annotation."""
_TEMPLATE = re.compile(r"^\[([^\]]*\bM\b[^\]]*)\]")

# Every unit a model declares, as SI base-unit exponents (FMI 2.0 BaseUnit attributes).
UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "A": {"A": 1},
    "Hz": {"s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "Pa.s/m3": {"kg": 1, "m": -4, "s": -1},
    "kg": {"kg": 1},
    "kg/m3": {"kg": 1, "m": -3},
    "m": {"m": 1},
    "m/A": {"m": 1, "A": -1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "m3": {"m": 3},
    "m3/(s.Pa)": {"kg": -1, "m": 4, "s": 1},
    "m3/s": {"m": 3, "s": -1},
    "rad": {"rad": 1},
    "s": {"s": 1},
}


def completed(root: Element, variables: list, units: dict[str, str], bounds: dict, feedthrough: dict,
              choices: dict[str, tuple[str, ...]] | None = None) -> Element:
    """Write into pythonfmu's model description ``root`` what it leaves out.

    Parameters
    ----------
    root : Element
        ``fmiModelDescription``, as pythonfmu's ``Fmi2Slave.to_xml`` made it.
    variables : list
        The slave's pythonfmu variables, in model-description order.
    units : dict of str to str
        Each real variable's unit (a key of :data:`UNITS`).
    bounds : dict
        Each parameter's rule (``minimum``, ``maximum``: inclusive bounds or None).
    feedthrough : dict of str to tuple of str
        Each output that depends on inputs, and those inputs.
    choices : dict of str to tuple of str, optional
        Each choice parameter (registered as an Integer) and its names, numbered from 1.

    Returns
    -------
    Element
        ``root``, completed.
    """
    choices = choices or {}
    for element, variable in zip(root.find("ModelVariables"), variables):
        unit = units.get(variable.name)
        if unit is not None:
            element.find("Real").set("unit", unit)
        if variable.name in choices:
            typed = element.find("Integer")
            typed.set("declaredType", _type_name(root, variable.name))
            typed.set("min", "1")
            typed.set("max", str(len(choices[variable.name])))
            element.set("description", f"{element.get('description', '')} ({_numbering(choices[variable.name])})")
            continue
        rule = bounds.get(variable.name)
        typed = element.find("Real") if element.find("Real") is not None else element.find("Integer")
        if rule is not None and typed is not None:  # the rule's inclusive bounds, for hosts
            for attribute, limit in (("min", rule.minimum), ("max", rule.maximum)):
                if limit is not None:
                    typed.set(attribute, f"{limit:.16g}" if typed.tag == "Real" else str(int(limit)))
    definitions = Element("UnitDefinitions")
    for name in sorted(set(units.values())):
        unit = SubElement(definitions, "Unit", name=name)
        SubElement(unit, "BaseUnit", {key: str(value) for key, value in UNITS[name].items()})
    root.insert(list(root).index(root.find("CoSimulation")) + 1, definitions)
    if choices:
        types = Element("TypeDefinitions")
        for name, names in choices.items():
            simple = SubElement(types, "SimpleType", name=_type_name(root, name), description=f"{name}: {_numbering(names)}")
            SubElement(simple, "Integer", min="1", max=str(len(names)))
        root.insert(list(root).index(definitions) + 1, types)
    _vendor_annotation(root, variables, choices)
    _model_structure(root, variables, feedthrough)
    return root


def _numbering(names: tuple[str, ...]) -> str:
    """``"1 = steady, 2 = none, 3 = unsteady"``."""
    return ", ".join(f"{value} = {item}" for value, item in enumerate(names, start=1))


def _type_name(root: Element, parameter: str) -> str:
    """The ``SimpleType`` of a choice parameter: ``Line.friction``."""
    return f"{root.get('modelName')}.{parameter}"


def _vendor_annotation(root: Element, variables: list, choices: dict[str, tuple[str, ...]]) -> None:
    """The unit templates and the choices' names as a vendor annotation, before the model
    variables (FMI 2.0's order)."""
    found = [(v.name, m.group(1)) for v in variables if (m := _TEMPLATE.match(v.description or ""))]
    if not found and not choices:
        return
    annotations = Element("VendorAnnotations")
    # FMI 2.0 allows one element in a Tool annotation: the one that holds ours.
    tool = SubElement(SubElement(annotations, "Tool", name=TOOL), "Metadata")
    if found:
        templates = SubElement(tool, "UnitTemplates")
        for name, unit in found:
            SubElement(templates, "Template", variable=name, unit=unit)
    if choices:
        listed = SubElement(tool, "Choices")
        for name, names in choices.items():
            choice = SubElement(listed, "Choice", variable=name)
            for value, item in enumerate(names, start=1):
                SubElement(choice, "Item", name=item, value=str(value))
    root.insert(list(root).index(root.find("ModelVariables")), annotations)


def _model_structure(root: Element, variables: list, feedthrough: dict) -> None:
    """``Outputs`` with their dependencies and ``InitialUnknowns`` (FMI indices are 1-based)."""
    index = {v.name: i + 1 for i, v in enumerate(variables)}
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    outputs = [v for v in variables if v.causality == Fmi2Causality.output]
    if outputs:
        node = SubElement(structure, "Outputs")
        for v in outputs:
            depends = feedthrough.get(v.name, ())
            SubElement(node, "Unknown", index=str(index[v.name]),
                       dependencies=" ".join(str(i) for i in sorted(index[d] for d in depends)))
    initial = [v for v in variables if v.causality in (Fmi2Causality.output, Fmi2Causality.calculatedParameter)]
    if initial:
        node = SubElement(structure, "InitialUnknowns")
        for v in initial:
            SubElement(node, "Unknown", index=str(index[v.name]))
