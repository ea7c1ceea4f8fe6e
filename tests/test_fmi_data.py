"""What crosses the FMI boundary as data: a rejected parameter (a JSON log message in its own
category), a variable's unit template and a choice parameter's names (the vendor annotation in
the model description), never read out of log text or descriptions."""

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


@pytest.mark.parametrize("name", ["Line", "Servovalve", "Cylinder", "SignalSource", "FlowSource", "PIDController"])
def test_every_choice_travels_as_a_numbered_integer_with_its_names(fmu_dir, name):
    """Each choice parameter (a rule of names) is an FMI Integer: declaredType <Model>.<name> with
    min 1, max n and the numbering, the names as data in the vendor annotation, in the rule's
    order, and the catalog reads exactly those, with the start value by name."""
    import models
    from orchestrator.core.annotations import read_choices
    from orchestrator.core.catalog import read_component_type

    fmu = fmu_dir / f"{name}.fmu"
    root = _model_description(fmu)
    rules = {f.name: f.metadata["rule"].choices for f in models.COMPONENTS[name].Parameters.declarations()
             if f.metadata["rule"].choices}
    assert rules and read_choices(fmu) == {p: {c: k for k, c in enumerate(cs, start=1)} for p, cs in rules.items()}
    types = {t.get("name"): t for t in root.findall("TypeDefinitions/SimpleType")}
    t = read_component_type(fmu)
    for parameter, choices in rules.items():
        element = root.find(f"ModelVariables/ScalarVariable[@name='{parameter}']/Integer")
        declared = types[element.get("declaredType")]
        assert element.get("declaredType") == f"{name}.{parameter}"
        assert (element.get("min"), element.get("max")) == ("1", str(len(choices)))
        assert declared.find("Integer").get("max") == str(len(choices))
        assert declared.get("description").endswith(", ".join(f"{k} = {c}" for k, c in enumerate(choices, 1)))
        default = getattr(models.COMPONENTS[name].Parameters(), parameter)
        assert element.get("start") == str(choices.index(default) + 1) and t.variables[parameter].start == default


def test_a_choice_is_given_by_name_and_a_wrong_one_is_refused_with_the_names(fmu_dir, tmp_path):
    """A scenario names a choice (the FMU gets its number); a wrong name is a located error listing
    the valid ones; a number that names no choice, set by a host, fails the FMU's initialisation
    with the rule."""
    from test_cli import orchestrate

    from orchestrator.core import fmu_backend, runner
    from orchestrator.core.errors import InitializationFailed

    scenario = ROOT / "scenarios" / "step_response.yaml"
    done = orchestrate("validate", scenario, "--set", "line_a.friction=laminar")
    assert done.returncode == 2 and "line_a.friction=laminar: 'laminar': must be one of 'steady', 'none', " \
                                   "'unsteady'" in done.stderr, done.stderr
    system = runner.load(scenario, ["line_a.friction=unsteady"], build=False)
    assert system.instances["line_a"].parameters["friction"] == "unsteady"
    line = fmu_backend.FmuBackend().instantiate(system.instances["line_a"])
    try:
        vr = line._variables["friction"].valueReference
        line.set_parameters({"friction": "unsteady"})
        line.enter_initialization(0.0, 0.1)
        assert line._fmu.getInteger([vr]) == [3]
        line._fmu.setInteger([vr], [7])
        with pytest.raises(InitializationFailed) as failed:
            line.initialize()
        assert failed.value.problems == [("friction", "friction = 7: must be one of 'steady', 'none', 'unsteady'")]
    finally:
        line.close()
