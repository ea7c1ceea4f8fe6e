"""What crosses the FMI boundary as data: a rejected parameter (a JSON log message in its own
category) and a variable's unit template (a vendor annotation in the model description), never
read out of log text or descriptions."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _model_description(fmu: Path) -> ElementTree.Element:
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def test_unit_templates_travel_as_a_vendor_annotation(fmu_dir):
    """The controller's Kp is [A/M] (A per unit of the measurement): the model description says so in
    VendorAnnotations/Tool[servo-line]/Metadata/UnitTemplates, placed where FMI 2.0 wants it (after the
    default experiment, before the variables), and the catalog reads exactly that."""
    from orchestrator.core.catalog import read_component_type

    root = _model_description(fmu_dir / "PIDController.fmu")
    order = [child.tag for child in root]
    assert order.index("DefaultExperiment") < order.index("VendorAnnotations") < order.index("ModelVariables")
    tool, = root.findall("VendorAnnotations/Tool")
    assert tool.get("name") == "servo-line"
    declared = {t.get("variable"): t.get("unit") for t in tool.findall("Metadata/UnitTemplates/Template")}
    assert declared["Kp"] == "A/M" and declared["Ki"] == "A/(M*s)" and declared["Kd"] == "A*s/M"
    assert declared["reference"] == "M" and "sample_time" not in declared
    assert read_component_type(fmu_dir / "PIDController.fmu").unit_templates == declared


def test_without_the_annotation_a_description_is_only_text(fmu_dir, tmp_path):
    """The same FMU with its vendor annotation taken out: its descriptions still start with [A/M],
    and the catalog finds no template in them."""
    from orchestrator.core.catalog import read_component_type

    source = fmu_dir / "PIDController.fmu"
    copy = tmp_path / "PIDController.fmu"
    root = _model_description(source)
    root.remove(root.find("VendorAnnotations"))
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(copy, "w") as new:
        for item in old.infolist():
            data = ElementTree.tostring(root) if item.filename == "modelDescription.xml" else old.read(item)
            new.writestr(item, data)
    t = read_component_type(copy)
    assert t.variables["Kp"].description.startswith("[A/M]")
    assert t.unit_templates == {} and t.unit_template("Kp") is None


def test_a_rejected_parameter_travels_as_data(fmu_dir):
    """A Line told length = -1 m refuses to initialise: the problem the master gets names the
    parameter from the FMU's JSON message (category servoLineRejection, declared in its
    LogCategories), whose fields are the rule's; the JSON is not in the log people read."""
    from orchestrator.core import fmu_backend, runner
    from orchestrator.core.errors import InitializationFailed

    categories = {c.get("name") for c in _model_description(fmu_dir / "Line.fmu").findall("LogCategories/Category")}
    assert fmu_backend.REJECTION in categories
    system = runner.load(ROOT / "scenarios" / "step_response.yaml", build=False)
    line = fmu_backend.FmuBackend().instantiate(system.instances["line_a"])
    try:
        line.set_parameters({"length": -1.0, "diameter": 0.0})
        line.enter_initialization(0.0, 0.1)
        with pytest.raises(InitializationFailed) as failed:
            line.initialize()
        assert failed.value.problems == [("length", "length = -1 m: must be > 0"),
                                         ("diameter", "diameter = 0 m: must be > 0")]
        assert [r["parameter"] for r in line._rejections] == ["length", "diameter"]
        assert line._rejections[0]["value"] == -1.0 and line._rejections[0]["rule"] == "must be > 0"
        assert any("parameter length = -1 m" in entry for entry in line.log)
        assert not any(entry.split("] ", 1)[-1].startswith("{") for entry in line.log)
        json.dumps(line._rejections)  # plain data
    finally:
        line.close()


def test_an_fmu_that_sends_no_data_is_reported_unlocated(fmu_dir, monkeypatch):
    """Another tool's FMU logs its reasons only as text: the master reports them as the FMU's,
    without guessing a parameter from the words."""
    from orchestrator.core import fmu_backend, runner
    from orchestrator.core.errors import InitializationFailed

    monkeypatch.setattr(fmu_backend, "REJECTION", "someOtherTool")  # our JSON lines are then not recognised
    system = runner.load(ROOT / "scenarios" / "step_response.yaml", build=False)
    line = fmu_backend.FmuBackend().instantiate(system.instances["line_a"])
    try:
        line.set_parameters({"length": -1.0})
        line.enter_initialization(0.0, 0.1)
        with pytest.raises(InitializationFailed) as failed:
            line.initialize()
        (where, message), = failed.value.problems
        assert where is None and "length = -1 m: must be > 0" in message
    finally:
        line.close()
