"""This tool's data in an FMU's vendor annotation: what the catalog reads beyond FMI.

Our FMUs carry ``<VendorAnnotations><Tool name="servo-line"><Metadata>`` (FMI 2.0 allows one
element in a tool's annotation), written by :mod:`fmus._model_description`:

- ``<UnitTemplates><Template variable="Kp" unit="A/M"/>``: the unit of a unit-generic variable in
  terms of the signal unit ``M``;
- ``<Choices><Choice variable="kind"><Item name="step" value="2"/>``: a choice parameter, an FMI
  Integer that a scenario sets by name.

Another tool's FMU has none of it: the readers then give nothing.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

TOOL = "servo-line"
"""The tool name of our FMUs' vendor annotation."""


def _annotation(fmu: Path):
    """This tool's metadata in an FMU's vendor annotations (:data:`TOOL`), or None."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            return metadata(ElementTree.fromstring(archive.read("modelDescription.xml")))
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return None


def metadata(root: ElementTree.Element):
    """This tool's metadata (``VendorAnnotations/Tool[@name=servo-line]/Metadata``) in the model
    description ``root``, or None."""
    return next((tool.find("Metadata") for tool in root.findall("VendorAnnotations/Tool") if tool.get("name") == TOOL),
                None)


def read_unit_templates(fmu: Path) -> dict[str, str]:
    """The unit templates of an FMU's vendor annotation (:data:`TOOL`); none for another tool's FMU.

    Parameters
    ----------
    fmu : Path
        The ``.fmu`` file.

    Returns
    -------
    dict[str, str]
        Variable name -> unit template (``"A/M"``); empty if the FMU or its model description
        cannot be read, or has no such annotation.
    """
    tool = _annotation(fmu)
    if tool is None:
        return {}
    return {t.get("variable"): t.get("unit") for t in tool.findall("UnitTemplates/Template")
            if t.get("variable") and t.get("unit")}


def read_choices(fmu: Path) -> dict[str, dict[str, int]]:
    """The choice parameters of the ``.fmu`` file ``fmu``'s vendor annotation (:data:`TOOL`):
    Integer parameters that a scenario sets by name (``kind: trapezoid``), the FMU by number.
    Variable name -> {name: number}, in the declared order; empty as for :func:`read_unit_templates`."""
    return choices_in(_annotation(fmu))


def choices_in(tool) -> dict[str, dict[str, int]]:
    """The choices of this tool's metadata element ``tool`` (:func:`metadata`; None: none)."""
    if tool is None:
        return {}
    choices = {}
    for choice in tool.findall("Choices/Choice"):
        try:
            items = {item.get("name"): int(item.get("value")) for item in choice.findall("Item")}
        except (TypeError, ValueError):
            continue
        if choice.get("variable") and items:
            choices[choice.get("variable")] = items
    return choices
