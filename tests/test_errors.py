"""Every bad input gets a clear error naming file, line, key and what is wrong, and writes nothing."""

from __future__ import annotations

import re

import pytest

import models
from conftest import seed_system
from orchestrator import cli
from orchestrator.core import runner
from orchestrator.core.errors import ScenarioError, SimulationError


def problems_of(path, overrides=()):
    with pytest.raises(ScenarioError) as info:
        system = runner.load(path, overrides, say=lambda message: None)
        from orchestrator.core.master import prepare
        prepare(system, runner.backend("fmu")).close()
    return [str(p) for p in info.value.problems]


def line_of(path, text):
    """The 1-based line of the first occurrence of ``text`` in the file."""
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if text in line:
            return number
    raise AssertionError(f"{text!r} not in {path}")


BAD_CASES = {
    # name: (edit of the seed scenario, expected regular expression, text on the reported line)
    "unknown type": (("type: Cylinder", "type: Cilinder"),
                     r"components\.cylinder\.type: unknown component type 'Cilinder' \(did you mean 'Cylinder'\?\); "
                     r"types in \S+: Cylinder, FlowSource, Line", "type: Cilinder"),
    "unknown instance": (("[line_b.b, valve.B]", "[line_b.b, valv.B]"),
                         r"connections\[4\]: 'valv\.B': no component 'valv' in the scenario \(did you mean 'valve'\?\)",
                         "valv.B"),
    "unknown port": (("[line_a.b, cylinder.A]", "[line_a.b, cylinder.P]"),
                     r"connections\[2\]: 'cylinder\.P' is not a port or signal of cylinder \(Cylinder\); "
                     r"ports: A, B", "cylinder.P"),
    "unknown parameter": (("{length: 10 in, sections: 4}", "{lenght: 10 in, sections: 4}"),
                          r"components\.line_a\.parameters\.lenght: Line has no parameter 'lenght' \(did you mean "
                          r"'length'\?\); parameters: length, diameter", "lenght"),
    "missing value": (("{length: 10 in, sections: 4}", "{length: , sections: 4}"),
                      r"components\.line_a\.parameters\.length: missing value", "length: ,"),
    "bad unit": (("{length: 10 in, sections: 4}", "{length: 10 psi, sections: 4}"),
                 r"components\.line_a\.parameters\.length: '10 psi' has the dimension .*mass.* but m .* is expected",
                 "10 psi"),
    "unparseable unit": (("{length: 10 in, sections: 4}", "{length: 10 furlongz, sections: 4}"),
                         r"'10 furlongz' is not a quantity pint understands", "furlongz"),
    "C to C": (("[cylinder.B, line_b.a]", "[line_a.b, line_b.a]"),
               r"connections\[3\]: 'line_a\.b' and 'line_b\.a' are both C-type \(lines, volumes\) ports; a connection "
               r"joins a C-type and a Q-type port: put a valve, cylinder or source between them", "[line_a.b, line_b.a]"),
    "Q to Q": (("[valve.A, line_a.a]", "[valve.A, cylinder.A]"),
               r"connections\[1\]: 'valve\.A' and 'cylinder\.A' are both Q-type .* ports; .* put a volume or a line "
               r"between them", "[valve.A, cylinder.A]"),
    "port connected twice": (("[line_b.b, valve.B]", "[line_b.b, valve.A]"),
                             r"port 'valve\.A' is already connected at .*connections\[1\]", "[line_b.b, valve.A]"),
    "stop time zero": (("stop_time: 0.3 s", "stop_time: 0 s"), r"stop_time: stop_time = 0 s must be positive",
                       "stop_time"),
    "stop time negative": (("stop_time: 0.3 s", "stop_time: -1 s"), r"stop_time = -1 s must be positive",
                           "stop_time"),
    "stop time not a time": (("stop_time: 0.3 s", "stop_time: 3 m"), r"stop_time: '3 m' has the dimension",
                             "stop_time"),
    "unknown top-level key": (("stop_time: 0.3 s", "stop_time: 0.3 s\nstoptime: 1 s"),
                              r"stoptime: unknown key \(did you mean 'stop_time'\?\)", "stoptime"),
    "signal unit mismatch": (("[signal.y, valve.i]", "[cylinder.v, valve.i]"),
                             r"'cylinder\.v' is in m/s but 'valve\.i' in A", "[cylinder.v, valve.i]"),
    "two outputs": (("[signal.y, valve.i]", "[signal.y, cylinder.v]"), r"are both outputs", "[signal.y, cylinder.v]"),
    "port to signal": (("[signal.y, valve.i]", "[signal.y, valve.A]"), r"'valve\.A' is a hydraulic port and "
                                                                        r"'signal\.y' a signal", "[signal.y, valve.A]"),
    "port variable": (("[valve.A, line_a.a]", "[valve.A.p, line_a.a]"), r"'valve\.A\.p' is a variable of port A; "
                                                                       r"connect the port itself", "valve.A.p"),
    "duplicate key": (("  valve: {type: Servovalve}", "  valve: {type: Servovalve}\n  valve: {type: Servovalve}"),
                      r"components\.valve: the key 'valve' appears more than once", None),
    "non-physical value": (("{length: 10 in, sections: 4}", "{length: 10 in, sections: 4, diameter: -0.25 in}"),
                           r"components\.line_a\.parameters\.diameter: line_a \(Line\) rejects diameter = -0\.00635 m: "
                           r"must be > 0", "diameter: -0.25 in"),
    "negative length": (("{length: 10 in, sections: 4}", "{length: -10 in, sections: 4}"),
                        r"components\.line_a\.parameters\.length: line_a \(Line\) rejects length = -0\.254 m: "
                        r"must be > 0", "length: -10 in"),
    "sections negative": (("{length: 10 in, sections: 4}", "{length: 10 in, sections: -2}"),
                          r"sections = -2 must be >= 0", "sections: -2"),
    "bad step": (("step: auto", "step: soon"), r"step: 'soon' is not a quantity", "step:"),
    "record unknown": (("record: [valve.i,", "record: [valve.j,"),
                       r"record\[0\]: 'valve\.j': valve \(Servovalve\) has no input or output 'j'", "record:"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_scenario_names_file_line_key_and_problem(fmu_dir, write_scenario, case):
    (old, new), pattern, line_text = BAD_CASES[case]
    text = seed_system()
    assert old in text
    path = write_scenario(text.replace(old, new, 1))
    found = problems_of(path)
    matching = [p for p in found if re.search(pattern, p)]
    assert matching, f"no problem matches {pattern!r} in {found}"
    if line_text is not None:
        assert matching[0].startswith(f"{path}:{line_of(path, line_text)} ")


def test_an_explicit_step_must_leave_every_line_a_section(write_scenario):
    path = write_scenario(seed_system(step="1 ms", sections=0))
    found = problems_of(path)
    assert any(re.search(rf"^{re.escape(str(path))}:3 step: step = 0\.001 s is longer than twice the wave travel time "
                         r"of line_a \(0\.000228\d* s\), which would leave it no section", p) for p in found), found


def test_an_explicit_step_far_from_the_lines_given_sections_is_refused(write_scenario):
    path = write_scenario(seed_system(step="1 ms", sections=4))
    found = problems_of(path)
    assert any(re.search(rf"^{re.escape(str(path))}:3 step: line_a \(Line\) rejects time_step = 0\.001 s: with 4 "
                         r"sections this makes the wave speed -94 % off c0 = 1113\.86 m/s; use sections = 1 for this "
                         r"step", p) for p in found), found


def test_missing_keys_are_reported_together(write_scenario):
    path = write_scenario("description: nothing here\n")
    found = problems_of(path)
    for key in ("stop_time", "components", "connections"):
        assert any(f"{key}: missing" in p for p in found), found


def test_missing_type_and_unconnected_port(write_scenario):
    text = seed_system().replace("  cylinder: {type: Cylinder}", "  cylinder: {parameters: {mass: 10 kg}}")
    found = problems_of(write_scenario(text))
    assert any("components.cylinder.type: missing" in p for p in found), found
    text = seed_system().replace("  - [cylinder.B, line_b.a]\n", "")
    found = problems_of(write_scenario(text))
    assert any("port B of cylinder (Cylinder) is not connected" in p for p in found), found
    assert any("port a of line_b (Line) is not connected" in p for p in found), found


def test_invalid_yaml_names_the_line(write_scenario):
    path = write_scenario("stop_time: 1 s\ncomponents: [unclosed\n")
    found = problems_of(path)
    assert re.match(rf"{re.escape(str(path))}:\d+: not valid YAML", found[0]), found


@pytest.mark.parametrize("override, pattern", [
    ("lina.length=1 m", r"--set lina\.length=1 m: no component 'lina' in the scenario \(did you mean 'line_a'\?\)"),
    ("line_a.lenth=1 m", r"--set line_a\.lenth=1 m: Line has no parameter 'lenth' \(did you mean 'length'\?\)"),
    ("line_a.length", r"--set line_a\.length: expected INSTANCE\.PARAMETER=VALUE"),
    ("line_a.length=2 s", r"--set line_a\.length=2 s: '2 s' has the dimension \[time\]"),
])
def test_bad_set_overrides(write_scenario, override, pattern):
    found = problems_of(write_scenario(seed_system()), [override])
    assert any(re.search(pattern, p) for p in found), found


def test_set_overrides_take_unit_strings(write_scenario):
    system = runner.load(write_scenario(seed_system()), ["line_a.length=100 in", "signal.amplitude=20 mA"],
                         say=lambda message: None)
    assert system.instances["line_a"].parameters["length"] == pytest.approx(2.54)
    assert system.instances["signal"].parameters["amplitude"] == pytest.approx(0.02)


def test_unit_generic_source_without_a_unit_to_follow(write_scenario):
    text = seed_system().replace("  - [signal.y, valve.i]\n", "")
    found = problems_of(write_scenario(text))
    assert any("components.signal.parameters.amplitude: '5 mA' has the dimension [current]" in p
               and "drives no input with a unit" in p for p in found), found


def test_cli_reports_scenario_errors_with_exit_code_2_and_writes_nothing(write_scenario, tmp_path, capsys):
    path = write_scenario(seed_system().replace("type: Cylinder", "type: Cilinder"))
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "error: the scenario has 1 problem:" in err and "Cilinder" in err and "Traceback" not in err
    assert not out.exists()
    assert not list(tmp_path.glob(".out*"))


def test_a_failed_run_leaves_no_result_and_keeps_an_earlier_one(write_scenario, tmp_path, capsys, monkeypatch):
    path = write_scenario(seed_system(stop_time="0.05 s"))
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--backend", "in-process"]) == 0
    before = (out / "results.csv").read_bytes()

    # The models' classes are compiled (immutable types): the failure is injected into the cylinder's
    # instance, stepped by the Python loop (no kernel), as a StepError of its step would surface.
    from orchestrator.core.inprocess import InProcessInstance

    original = InProcessInstance.do_step

    def failing(self, t, h):
        if self.name == "cylinder" and t > 0.02:
            raise SimulationError(self.name, t, str(models.StepError("chamber A pressure exploded (test)")))
        original(self, t, h)

    monkeypatch.setattr(InProcessInstance, "kernel", lambda self: None)
    monkeypatch.setattr(InProcessInstance, "do_step", failing)
    assert cli.main(["run", str(path), "--out", str(out), "--backend", "in-process", "--set",
                     "cylinder.mass=50 kg"]) == 1
    err = capsys.readouterr().err
    assert re.search(r"the simulation failed: cylinder at t = 0\.02\d* s: chamber A pressure exploded", err), err
    assert (out / "results.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scenario.yaml"]


def test_out_must_be_a_folder(write_scenario, tmp_path, capsys):
    path = write_scenario(seed_system())
    (tmp_path / "taken").write_text("not a folder")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "taken")]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert (tmp_path / "taken").read_text() == "not a folder"


def test_a_missing_scenario_file_is_a_clear_error(tmp_path, capsys):
    assert cli.main(["validate", str(tmp_path / "nowhere.yaml")]) == 2
    assert "nowhere.yaml: cannot read the scenario" in capsys.readouterr().err


def test_numbers_yaml_reads_as_text_are_numbers_in_si(write_scenario):
    system = runner.load(write_scenario(seed_system(stop_time="1e-3")), say=lambda message: None)
    assert system.stop_time == 1e-3


def test_auto_step_needs_a_line(write_scenario):
    path = write_scenario("""\
        stop_time: 1 ms
        components:
          source: {type: PressureSource}
          volume: {type: Volume}
          end: {type: FlowSource}
        connections:
          - [source.port, volume.a]
          - [volume.b, end.port]
        """)
    found = problems_of(path)
    assert any("step: auto takes the step from the lines, and this scenario has none" in p for p in found), found
