"""One way into a System from data: a scenario from a mapping or text, checked as a file is, and
typed changes of a resolved system (System.with_parameters), with located errors."""

from __future__ import annotations

import pytest

from conftest import INCH, SCENARIOS
from orchestrator.core import runner
from orchestrator.core.errors import Location, ScenarioError
from orchestrator.core.schema import Value, load_scenario, scenario_from_mapping, scenario_from_text


def line_study(**line) -> dict:
    return {"stop_time": 0.01,
            "components": {"source": {"type": "FlowSource", "parameters": {"flow": 1e-6}},
                           "line": {"type": "Line", "parameters": {"length": "10 in", **line}},
                           "end": {"type": "PressureSource"}},
            "connections": [["source.port", "line.a"], ["line.b", "end.port"]]}


def test_a_mapping_and_its_yaml_text_make_the_same_system(fmu_dir):
    data = line_study(sections=4)
    text = """\
stop_time: 0.01
components:
  source: {type: FlowSource, parameters: {flow: 1.0e-6}}
  line: {type: Line, parameters: {length: 10 in, sections: 4}}
  end: {type: PressureSource}
connections:
  - [source.port, line.a]
  - [line.b, end.port]
"""
    from_data = runner.from_mapping(data, "my study", build=False)
    from_text = runner.from_text(text, "my study", build=False)
    assert from_data.instances["line"].parameters == from_text.instances["line"].parameters
    assert from_data.instances["line"].parameters["length"] == pytest.approx(10 * INCH, rel=1e-15)
    assert [(k.src, k.dst) for k in from_data.links] == [(k.src, k.dst) for k in from_text.links]
    assert from_data.stop_time == from_text.stop_time == 0.01
    assert str(from_data.scenario.path) == "my study"


def test_a_mapping_is_checked_as_a_file_is_every_problem_named_without_a_line():
    data = line_study(lenght="1 m")
    data["stop_tme"] = 1
    data["connections"].append(["line.a"])
    with pytest.raises(ScenarioError) as e:
        scenario_from_mapping(data, "my study")
    messages = [str(p) for p in e.value.problems]
    assert any(m.startswith("my study stop_tme: unknown key (did you mean 'stop_time'?)") for m in messages), messages
    assert any("connections[2]" in m and "is not a pair" in m for m in messages)
    assert all(p.where.line is None and p.where.source == "my study" for p in e.value.problems)


def test_a_wrong_parameter_of_a_mapping_is_found_where_a_files_would_be(fmu_dir):
    with pytest.raises(ScenarioError, match="my study components.line.parameters.lenght: Line has no parameter "
                                            "'lenght' .did you mean 'length'"):
        runner.from_mapping(line_study(lenght="1 m"), "my study", build=False)


def test_text_is_checked_with_lines():
    with pytest.raises(ScenarioError) as e:
        scenario_from_text("stop_time: 1\ncomponents: {}\nconnections: []\nrecrod: []\n", "pasted")
    (problem,) = e.value.problems
    assert (problem.where.source, problem.where.line, problem.where.path) == ("pasted", 4, "recrod")


def test_with_parameters_converts_and_checks_as_the_scenario_does(fmu_dir):
    system = runner.load(SCENARIOS / "step_response.yaml", build=False)
    changed = system.with_parameters({"line_a.length": "100 in", ("cylinder", "mass"): 50, "stop_time": "0.1 s"})
    assert changed.instances["line_a"].parameters["length"] == pytest.approx(100 * INCH, rel=1e-15)
    assert changed.instances["cylinder"].parameters["mass"] == 50.0
    assert changed.stop_time == 0.1 and changed.record == system.record
    assert changed.scenario.overrides[-3:] == ("line_a.length=100 in", "cylinder.mass=50", "stop_time=0.1 s")
    assert system.instances["line_a"].parameters["length"] == pytest.approx(10 * INCH)  # unchanged
    same = system.with_parameters({"line_a.length": changed.instances["line_a"].parameters["length"]})
    assert same.instances["line_a"].parameters["length"] == changed.instances["line_a"].parameters["length"]


def test_with_parameters_says_where_a_wrong_change_came_from(fmu_dir):
    system = runner.load(SCENARIOS / "step_response.yaml", build=False)
    where = Location("my-sweep.yaml", 7, "grid[0]")
    with pytest.raises(ScenarioError) as e:
        system.with_parameters({"line_a.length": Value("3 kg", where)})
    (problem,) = e.value.problems
    assert problem.where == where and "kg" in problem.message
    with pytest.raises(ScenarioError, match="no component 'line_c' in the scenario .did you mean"):
        system.with_parameters({"line_c.length": 1.0})
    with pytest.raises(ScenarioError, match="Line has no parameter 'lenght'"):
        system.with_parameters({"line_a.lenght": 1.0})


def test_a_file_and_its_mapping_agree(fmu_dir):
    """The same checks whatever the way in: the shipped step response read as a file and as the
    mapping PyYAML makes of it resolve to equal instances."""
    import yaml

    path = SCENARIOS / "step_response.yaml"
    from_file = runner.load(path, build=False)
    from_data = runner.from_mapping(yaml.safe_load(path.read_text()), str(path), build=False)
    assert {n: i.parameters for n, i in from_file.instances.items()} == \
        {n: i.parameters for n, i in from_data.instances.items()}
    assert [(k.src, k.dst) for k in from_file.links] == [(k.src, k.dst) for k in from_data.links]
    assert load_scenario(path).components.keys() == from_data.scenario.components.keys()
