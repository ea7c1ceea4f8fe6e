"""``orchestrate export-fmu`` (issue 6, item 5; issue 21, item 5): a scenario's system as one FMU
whose binary is the project's own (fmus/native/system_fmi2.c). It reproduces ``orchestrate run``
bit for bit, in FMPy and in the C host of tests/test_c_host.py (no Python process); OMSimulator,
fmuCheck and fmusim run it with nothing set; a component that cannot be instantiated is a logged
NULL, never a crash; a host's rounding remainder is a no-op, another step is refused."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import SCENARIOS
from test_c_host import Scenario, host, host_environment  # noqa: F401 (the host fixture)
from test_cli import orchestrate

STEP = 5.70087712549569e-05  # the seed system's Courant step, 10 in / (4 c0)


@pytest.fixture(scope="module")
def servo_fmu(fmu_dir, tmp_path_factory):
    path = tmp_path_factory.mktemp("container") / "servo.fmu"
    done = orchestrate("export-fmu", SCENARIOS / "step_response.yaml", "-o", path)
    assert done.returncode == 0, done.stderr
    assert "fixed step 5.70087713e-05 s" in done.stdout and "warning" not in done.stderr
    return path


def _run(system_overrides=()):
    from orchestrator.core import runner

    return runner.simulate(runner.load(SCENARIOS / "step_response.yaml", list(system_overrides), build=False))[1]


def test_the_container_is_a_valid_fmu_with_the_scenarios_outputs_and_parameters(servo_fmu):
    assert validate_fmu(str(servo_fmu)) == []
    md = read_model_description(str(servo_fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs == ["valve.i", "cylinder.v", "cylinder.x", "valve.A.p", "cylinder.A.p", "cylinder.B.p", "valve.B.p"]
    parameters = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    assert float(parameters["line_a.length"].start) == pytest.approx(0.254) and parameters["line_a.length"].unit == "m"
    assert float(parameters["line_a.time_step"].start) == STEP
    assert parameters["signal.kind"].type == "String" and parameters["signal.kind"].start == "step"
    assert md.defaultExperiment.stepSize == repr(STEP)
    with zipfile.ZipFile(servo_fmu) as z:
        names = z.namelist()
    assert "Container.zip" not in names and "resources/Line/binaries/linux64/Line.so" in names
    assert "binaries/linux64/servo_line_system.so" in names and "resources/container.json" not in names


def test_the_container_reproduces_orchestrate_run_bit_for_bit(servo_fmu):
    # Stepped at the Courant step, with a parameter changed through the container's own variable.
    for start, overrides in (({}, ()), ({"signal.amplitude": 0.01}, ("signal.amplitude=10 mA",))):
        result = _run(overrides)
        steps = len(result.time) - 1
        got = simulate_fmu(str(servo_fmu), step_size=STEP, output_interval=STEP, stop_time=steps * STEP,
                           start_values=start, output=["cylinder.v", "cylinder.x", "valve.A.p"])
        assert len(got) == len(result.time)
        for ref in ("cylinder.v", "cylinder.x", "valve.A.p"):
            assert np.array_equal(got[ref], result[ref]), (start, ref)


def test_the_container_takes_multiples_of_its_step_and_refuses_others(servo_fmu):
    result = _run()
    got = simulate_fmu(str(servo_fmu), step_size=10 * STEP, output_interval=10 * STEP, stop_time=500 * STEP,
                       output=["cylinder.v"])
    assert np.array_equal(got["cylinder.v"], result["cylinder.v"][:501:10])
    with pytest.raises(Exception, match="fmi2DoStep"):
        simulate_fmu(str(servo_fmu), step_size=1e-4, output_interval=1e-4, stop_time=1e-3, output=["cylinder.v"])


def test_a_closed_loop_in_one_fmu(fmu_dir, tmp_path):
    # The position PID loop (controller, valve, lines, cylinder, reference): the first 3000 steps.
    from orchestrator.core import runner

    path = tmp_path / "pid.fmu"
    assert orchestrate("export-fmu", SCENARIOS / "pid_position.yaml", "-o", path).returncode == 0
    _, result = runner.simulate(runner.load(SCENARIOS / "pid_position.yaml", build=False))
    got = simulate_fmu(str(path), step_size=STEP, output_interval=STEP, stop_time=3000 * STEP, output=["cylinder.x"])
    assert np.array_equal(got["cylinder.x"], result["cylinder.x"][:3001])


def test_volumes_are_exported_with_a_warning(fmu_dir, tmp_path):
    done = orchestrate("export-fmu", SCENARIOS / "lumped_lines.yaml", "-o", tmp_path / "lumped.fmu")
    assert done.returncode == 0 and "warning: line_a, line_b feed waves through" in done.stderr
    done = orchestrate("export-fmu", SCENARIOS / "lumped_lines.yaml", "-o", tmp_path / "lumped.zip")
    assert done.returncode == 2 and "must end in .fmu" in done.stderr


def test_the_whole_system_runs_in_the_c_host(host, servo_fmu, tmp_path):  # noqa: F811
    # The system FMU (C) and its nested FMUs (Python) in a C program, with the README's recipe.
    folder = tmp_path / "servo"
    with zipfile.ZipFile(servo_fmu) as z:
        z.extractall(folder)
    result = _run()
    scenario = Scenario(folder, STEP, 1000, {}, {}, ["cylinder.v", "cylinder.x"])
    done = scenario.run_host(host, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = np.loadtxt(done.stdout.splitlines(), comments="#", ndmin=2)
    assert rows.shape == (1001, 3)
    assert np.array_equal(rows[:, 1], result["cylinder.v"][:1001])
    assert math.isclose(rows[-1, 0], 1000 * STEP, rel_tol=1e-12)

