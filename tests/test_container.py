"""``orchestrate export-fmu`` (issue 6, item 5; issue 21, item 5): a scenario's system as one FMU
whose binary is the project's own (fmus/native/system_fmi2.c). It reproduces ``orchestrate run``
bit for bit, in FMPy and in the C host of tests/test_c_host.py (no Python process); OMSimulator,
fmuCheck and fmusim run it with nothing set; a component that cannot be instantiated is a logged
NULL, never a crash; a host's rounding remainder is a no-op, another step is refused."""

from __future__ import annotations

import dataclasses
import math
import re
import subprocess
import sys
import urllib.parse
import zipfile
from ctypes import byref
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2LastSuccessfulTime
from fmpy.validation import validate_fmu

from conftest import SCENARIOS
from test_c_host import Scenario, host, host_environment  # noqa: F401 (the host fixture)
from test_cli import orchestrate
from test_foreign_hosts import EMPTY, FMUCHECK, HOSTS, needs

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
    assert parameters["signal.kind"].type == "Integer" and parameters["signal.kind"].start == "2"  # a choice: step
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


# --- the project's own binary ------------------------------------------------------------------------
def _unzipped(fmu, folder):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    return folder


def test_the_system_fmus_binary_is_the_projects_and_exports_only_the_fmi_functions(servo_fmu, tmp_path):
    folder = _unzipped(servo_fmu, tmp_path / "servo")
    md = read_model_description(str(folder))
    assert md.coSimulation.modelIdentifier == "servo_line_system" and md.generationTool.startswith("servo-line")
    root = ET.parse(folder / "modelDescription.xml").getroot()
    capabilities = root.find("CoSimulation").attrib
    assert capabilities["canHandleVariableCommunicationStepSize"] == "false"
    assert capabilities["canGetAndSetFMUstate"] == capabilities["canSerializeFMUstate"] == "false"
    # A whole number of steps, a multiple of 500 (a host's 500 intervals are whole steps), at least the run.
    steps = float(md.defaultExperiment.stopTime) / STEP
    assert steps == pytest.approx(round(steps), abs=1e-9) and round(steps) % 500 == 0
    assert 0.3 <= float(md.defaultExperiment.stopTime) < 0.3 + 500 * STEP
    binary = folder / "binaries" / "linux64" / "servo_line_system.so"
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True)
    if symbols.returncode != 0:
        pytest.skip(f"no nm to list the binary's symbols: {symbols.stderr}")
    exported = {line.split()[-1] for line in symbols.stdout.splitlines() if line.split()[1] in "TDB"}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal"} <= exported, exported
    assert all(name.startswith("fmi2") for name in exported), exported
    needed = set(re.findall(r"Shared library: \[(.+?)\]", subprocess.run(["readelf", "-d", str(binary)],
                                                                          capture_output=True, text=True).stdout))
    assert "libc.so.6" in needed and needed <= {"libc.so.6", "libdl.so.2", "libm.so.6"}, needed


# --- foreign hosts, with nothing set in the environment ------------------------------------------------
OMSIMULATOR = HOSTS / "omsimulator" / "OMSimulator"


@pytest.fixture(scope="module")
def reference():
    """``orchestrate run`` of the step response: its times and piston velocity."""
    result = _run()
    return np.asarray(result.time), np.asarray(result["cylinder.v"])


@needs(OMSIMULATOR)
def test_omsimulator_runs_the_system_fmu_with_nothing_set(servo_fmu, reference, tmp_path):
    done = subprocess.run([str(OMSIMULATOR), str(servo_fmu), "--resultFile=out.csv", "--tempDir=tmp"], env=EMPTY,
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and "error:" not in text, text[-3000:]
    names = open(tmp_path / "out.csv").readline().strip().replace('"', "").split(",")
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    times, v = rows[:, 0], rows[:, names.index("cylinder.v")]
    assert times[-1] == pytest.approx(float(read_model_description(str(servo_fmu)).defaultExperiment.stopTime))
    # It writes a communication point more than once; every one of the run's times is there.
    index = np.rint(times / STEP).astype(int)
    np.testing.assert_allclose(times, index * STEP, rtol=1e-11, atol=0)
    time, ours = reference
    common = index < len(time)
    assert set(index[common]) == set(range(len(time)))
    worst = np.max(np.abs(v[common] - ours[index[common]])) / np.max(np.abs(ours))
    print(f"OMSimulator vs orchestrate run: cylinder.v within {worst:.3g} of its peak")
    assert worst <= 1e-9


@needs(FMUCHECK)
@pytest.mark.parametrize("options", [(), ("-h", repr(STEP))], ids=["its own step", "the fixed step"])
def test_fmucheck_runs_the_system_fmu_clean(options, servo_fmu, reference, tmp_path):
    done = subprocess.run([str(FMUCHECK), "-k", "cs", "-l", "4", *options, "-o", "out.csv", "-e", "check.log",
                           str(servo_fmu)], env=EMPTY, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    text = done.stdout + done.stderr + (tmp_path / "check.log").read_text()
    assert done.returncode == 0, text[-3000:]
    assert "[ERROR]" not in text and "[FATAL]" not in text and "Simulation finished successfully" in text, text[-3000:]
    names = open(tmp_path / "out.csv").readline().strip().replace('"', "").split(",")
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    time, ours = reference
    index = np.rint(rows[:, 0] / STEP).astype(int)
    common = index < len(time)
    assert common.sum() > 400 and np.all(np.isfinite(rows))
    # fmuCheck prints every value to 17 digits: the run's, to the bit.
    assert np.array_equal(rows[common, names.index("cylinder.v")], ours[index[common]])


# --- a component that cannot be instantiated ----------------------------------------------------------
FMPY_HOST = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
slave = FMU2Slave(guid=md.guid, unzipDirectory=sys.argv[1], modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="system")
try:
    slave.instantiate()
    print("instantiated")
except Exception as e:
    print("refused:", e)
slave.freeLibrary()
print("the host goes on", flush=True)
"""


def _break(folder, how: str) -> str:
    """The unzipped system FMU in ``folder`` broken ``how``; what its log must say."""
    config = folder / "resources" / "servo-line-system.txt"
    if how == "binary removed":
        (folder / "resources" / "Cylinder" / "binaries" / "linux64" / "Cylinder.so").unlink()
        return "cylinder (Cylinder): cannot load its binary"
    if how == "binary corrupted":
        (folder / "resources" / "Line" / "binaries" / "linux64" / "Line.so").write_bytes(b"not a library\n" * 100)
        return "line_a (Line): cannot load its binary"
    if how == "nested instantiate fails":  # the valve's Python code is gone: its own fmi2Instantiate says why
        (folder / "resources" / "Servovalve" / "resources" / "servo-line-slave.txt").unlink()
        return "valve (Servovalve): its fmi2Instantiate returned NULL"
    text = config.read_text().replace("component cylinder Cylinder", "component cylinder Cylinder extra")
    config.write_text(text)
    return "servo-line-system.txt:9: a component is: component NAME IDENTIFIER GUID FOLDER"


BROKEN = ["binary removed", "binary corrupted", "nested instantiate fails", "configuration broken"]


@pytest.mark.parametrize("how", BROKEN)
def test_a_component_that_cannot_be_instantiated_is_a_logged_null_in_fmpy(how, servo_fmu, tmp_path):
    folder = _unzipped(servo_fmu, tmp_path / "servo")
    said = _break(folder, how)
    done = subprocess.run([sys.executable, "-c", FMPY_HOST, str(folder)], capture_output=True, text=True,
                          timeout=300)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and "refused: Failed to instantiate model" in text, text[-3000:]
    assert said in text and text.rstrip().endswith("the host goes on"), text[-3000:]


@pytest.mark.parametrize("how", ["no Python for the components", "binary removed"])
def test_a_component_that_cannot_be_instantiated_is_a_logged_null_in_the_c_host(how, host, servo_fmu,  # noqa: F811
                                                                                tmp_path):
    folder = _unzipped(servo_fmu, tmp_path / "servo")
    scenario = Scenario(folder, STEP, 10, {}, {}, ["cylinder.v"])
    if how == "binary removed":
        said = _break(folder, how)
        done = scenario.run_host(host, tmp_path)
    else:  # the first component's own binary finds no Python and says so; the system FMU names it
        said = "signal (SignalSource): its fmi2Instantiate returned NULL"
        done = scenario.run_host(host, tmp_path, SERVO_LINE_PYTHON="/bin/false")
        assert "[signal] SignalSource: no usable Python" in done.stderr, done.stderr
    assert done.returncode == 1, (done.returncode, done.stderr)  # a refusal the host reports, not a crash
    assert said in done.stderr and "fmi2Instantiate of servo_line_system failed" in done.stderr, done.stderr


# --- stepping and the calling sequence, through FMPy with a logger that keeps the messages ----------------
class Logged:
    """The unzipped system FMU instantiated in this process; ``messages`` are what it logged.

    Through the orchestrator's logger (FMPy's C proxy that formats the messages holds one Python
    logger for the whole process: the orchestrator's, once it has run anything)."""

    def __init__(self, folder):
        from orchestrator.core import fmu_backend

        md = read_model_description(str(folder))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        key = next(fmu_backend._next_key)
        self.messages = fmu_backend._LOGS.setdefault(key, [])
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier="servo_line_system",
                               instanceName="system")
        self.slave.instantiate(callbacks=fmu_backend._callbacks(key))

    def refused(self, call, *args) -> str:
        """What the system FMU said when it refused ``call(*args)`` (fmi2Error)."""
        before = len(self.messages)
        with pytest.raises(FMICallException) as raised:
            call(*args)
        assert raised.value.status == 3, raised.value
        return "\n".join(self.messages[before:])

    def initialised(self) -> Logged:
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        return self


@pytest.fixture
def system(servo_fmu, tmp_path):
    logged = Logged(_unzipped(servo_fmu, tmp_path / "servo"))
    yield logged
    logged.slave.freeInstance()


def test_a_hosts_rounding_remainder_is_a_no_op_and_other_steps_are_refused(system):
    slave, v = system.initialised().slave, system.vr["cylinder.v"]
    slave.doStep(0.0, STEP)
    slave.doStep(STEP, 4.05e-15)  # OMSimulator's last step: nothing to do, the time stays a whole step
    assert slave.getReal([0]) == [STEP] and slave.getRealStatus(fmi2LastSuccessfulTime) == STEP
    slave.doStep(STEP + 4.05e-15, 2 * STEP)  # the host's time with the remainder is that whole step's
    assert slave.getReal([0]) == [3 * STEP] and slave.getReal([v]) == [_run()["cylinder.v"][3]]
    said = system.refused(slave.doStep, 3 * STEP, 1.5 * STEP)
    assert (f"communicationStepSize = {1.5 * STEP:.17g} s is not a whole number of the fixed step {STEP:.17g} s (it is "
            "1.5 steps)") in said, said
    assert f"currentCommunicationPoint = {4 * STEP:.17g} s, but the system is at" in system.refused(
        slave.doStep, 4 * STEP, STEP)
    assert "cannot be negative" in system.refused(slave.doStep, 3 * STEP, -STEP)
    slave.doStep(3 * STEP, 10 * STEP)  # refusals change nothing
    assert slave.getReal([0]) == [13 * STEP]


def test_calls_out_of_order_and_wrong_variables_are_refused_with_a_message(system):
    slave, vr = system.slave, system.vr
    assert "fmi2GetReal may not be called in the state 'instantiated'" in system.refused(slave.getReal, [0])
    assert "fmi2DoStep may not be called in the state 'instantiated'" in system.refused(slave.doStep, 0.0, STEP)
    slave.setReal([vr["line_a.length"]], [0.254])  # a parameter, before initialisation
    assert "cylinder.v (value reference 2) is an output" in system.refused(slave.setReal, [vr["cylinder.v"]], [1.0])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    assert "fmi2Terminate may not be called in the state 'initialization mode'" in system.refused(slave.terminate)
    assert slave.getInteger([vr["line_a.sections"]]) == [4] and slave.getInteger([vr["signal.kind"]]) == [2]  # step
    assert "line_a.sections, of type Integer" in system.refused(slave.getReal, [vr["line_a.sections"]])
    assert "value reference 999 is no variable" in system.refused(slave.getReal, [999])
    slave.exitInitializationMode()
    assert "fixed parameter" in system.refused(slave.setReal, [vr["line_a.length"]], [1.0])
    assert "canGetAndSetFMUstate is false" in system.refused(slave.getFMUstate)
    slave.doStep(0.0, STEP)
    slave.terminate()
    assert "fmi2DoStep may not be called in the state 'terminated'" in system.refused(slave.doStep, STEP, STEP)


def test_an_enumeration_is_set_and_got_with_the_integer_functions(servo_fmu, tmp_path):
    """The binary's type table: a variable the configuration types Enumeration (another tool's
    FMU's: the components' choices are Integers) is an Integer to fmi2Get/SetInteger."""
    folder = _unzipped(servo_fmu, tmp_path / "servo")
    config = folder / "resources" / "servo-line-system.txt"
    text = config.read_text()
    assert " Integer parameter line_a 2 line_a.sections =4\n" in text
    config.write_text(text.replace(" Integer parameter line_a 2 line_a.sections", " Enumeration parameter line_a 2 "
                                                                                 "line_a.sections"))
    system = Logged(folder)
    sections = system.vr["line_a.sections"]
    system.slave.setInteger([sections], [4])
    assert system.initialised().slave.getInteger([sections]) == [4]
    assert "of type Integer" in system.refused(system.slave.getReal, [sections])
    system.slave.freeInstance()


def test_a_nested_declared_type_becomes_the_system_fmus(fmu_dir, tmp_path, servo_fmu):
    """A nested variable's declared type is copied into the system FMU's TypeDefinitions, and the
    variable declares it: a choice's Integer type (the source's kind, step = 2), and an
    Enumeration's (another tool's FMU might have one: a synthetic one here)."""
    from fmpy.model_description import Item, ModelVariable, SimpleType

    from orchestrator.core import runner
    from orchestrator.exports import container
    from orchestrator.exports.ssp import resolved_parameters

    md = read_model_description(str(servo_fmu))
    kind = next(v for v in md.modelVariables if v.name == "signal.kind")
    assert (kind.type, kind.start, kind.declaredType.name) == ("Integer", "2", "SignalSource.kind")
    assert (kind.declaredType.min, kind.declaredType.max) == ("1", "5") and "2 = step" in kind.description
    system_ = runner.load(SCENARIOS / "step_response.yaml", build=False)
    plan = container.plan(system_, *resolved_parameters(system_))
    kind = next(v for v in plan.variables if v.name == "signal.kind")
    shape = SimpleType(name="WaveForm", type="Enumeration", items=[Item(name="constant", value="1"),
                                                                  Item(name="step", value="2")])
    source = ModelVariable(name="kind", valueReference=kind.source.valueReference, type="Enumeration",
                           causality="parameter", variability="fixed", description="waveform")
    source.declaredType = shape
    enumerated = dataclasses.replace(kind, source=source, start="2")
    variables = tuple(enumerated if v is kind else v for v in plan.variables)
    plan = dataclasses.replace(plan, variables=variables, types=container.declared_types(variables))
    (tmp_path / "modelDescription.xml").write_bytes(container.model_description(plan))
    md = read_model_description(str(tmp_path / "modelDescription.xml"))
    read = next(v for v in md.modelVariables if v.name == "signal.kind")
    assert read.type == "Enumeration" and read.start == "2" and read.declaredType.name == "WaveForm"
    assert [(i.name, i.value) for i in read.declaredType.items] == [("constant", "1"), ("step", "2")]
    assert " Enumeration parameter signal " in container.configuration(plan)


@pytest.mark.parametrize("form", ["file:///", "file:/", "file://localhost/"])
def test_the_resource_location_may_be_any_file_uri_with_escapes(form, servo_fmu, tmp_path):
    """``file:///abs``, ``file:/abs`` and ``file://localhost/abs``, percent-escaped: a folder with
    a space, a per cent sign and a non-ASCII letter in its name (the nested FMUs' locations are
    escaped in turn)."""
    from orchestrator.core import fmu_backend

    folder = _unzipped(servo_fmu, tmp_path / "a b%20ü" / "servo")
    md = read_model_description(str(folder))
    uri = form + urllib.parse.quote(str(folder / "resources").lstrip("/"))
    assert "%20" in uri and "%2520" in uri
    key = next(fmu_backend._next_key)
    fmu_backend._LOGS[key] = []
    callbacks = fmu_backend._callbacks(key)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier="servo_line_system",
                      instanceName="system")
    slave.component = slave.fmi2Instantiate(b"system", 1, md.guid.encode(), uri.encode(), byref(callbacks), 0, 0)
    assert slave.component, fmu_backend._LOGS[key]
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 5 * STEP)
    assert slave.getReal([md.modelVariables[2].valueReference]) == [_run()["cylinder.v"][5]]
    slave.freeInstance()
