"""The built FMUs through FMPy: build, model description, validation, simulation alone, errors."""

from __future__ import annotations

import ast
import ctypes
import functools
import math
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

import build_fmus
from fmus import SLAVES

ROOT = Path(__file__).resolve().parents[1]
NAMES = sorted(SLAVES)


def test_build_fmus_builds_every_fmu_from_a_clean_tree(tmp_path):
    dest = tmp_path / "fmus"
    done = subprocess.run([sys.executable, str(ROOT / "build_fmus.py"), "--dest", str(dest)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert sorted(p.stem for p in dest.glob("*.fmu")) == NAMES
    assert build_fmus.up_to_date(dest)
    with zipfile.ZipFile(dest / "Line.fmu") as z:
        names = z.namelist()
    assert "resources/models/line/moc.py" in names and "resources/fmus/_component.py" in names
    assert not [n for n in names if "__pycache__" in n]


@pytest.mark.parametrize("name", NAMES)
def test_fmu_passes_fmpy_validation(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


@pytest.mark.parametrize("name", NAMES)
def test_every_real_variable_declares_a_defined_unit(fmu_dir, name):
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    defined = {u.get("name") for u in root.iter("Unit")}
    reals = [(sv.get("name"), sv.find("Real")) for sv in root.iter("ScalarVariable") if sv.find("Real") is not None]
    assert reals
    for var, real in reals:
        assert real.get("unit") in defined, f"{name}.{var} has no defined unit"
    for sv in root.iter("ScalarVariable"):
        assert sv.get("description"), f"{name}.{sv.get('name')} has no description"


@pytest.mark.parametrize("name", NAMES)
def test_model_structure_lists_outputs_and_initial_unknowns(fmu_dir, name):
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    calculated = {v.name for v in md.modelVariables if v.causality == "calculatedParameter"}
    assert {u.variable.name for u in md.outputs} == outputs
    assert {u.variable.name for u in md.initialUnknowns} == outputs | calculated
    for u in md.outputs:  # no output feeds through from an input, except a line's (or volume's) waves
        deps = {d.name for d in u.dependencies}
        if name in ("Line", "Volume") and u.variable.name.endswith(".c"):
            other = "b" if u.variable.name.startswith("a.") else "a"
            assert deps == {f"{other}.p", f"{other}.q"}
        else:
            assert deps == set()


@pytest.mark.parametrize("name", NAMES)
def test_fmu_simulates_alone(fmu_dir, name):
    result = simulate_fmu(str(fmu_dir / f"{name}.fmu"))
    assert len(result) > 100
    for column in result.dtype.names:
        assert np.all(np.isfinite(result[column])), column


@functools.lru_cache(maxsize=None)
def _unzipped(fmu: Path) -> str:
    """Each FMU unzipped once per session (as the orchestrator does), into the session's folder."""
    from fmpy import extract

    return extract(str(fmu))


class Instance:
    """An FMU instance with its log, for the error tests."""

    def __init__(self, fmu: Path, name: str = "inst"):
        self.md = read_model_description(str(fmu))
        self.log: list[str] = []

        def logger(component, instance, status, category, message):
            self.log.append(message.decode())

        self._logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        addLoggerProxy(ctypes.byref(self._callbacks))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=_unzipped(fmu),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def start(self, reals=None, integers=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (reals or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        for name, value in (integers or {}).items():
            self.fmu.setInteger([self.vr[name]], [value])
        self.fmu.exitInitializationMode()


@pytest.mark.parametrize("fmu, reals, integers, expected", [
    ("Line", {"length": -1.0}, {}, ["length = -1 m: must be > 0"]),
    ("Line", {"diameter": 0.0}, {}, ["diameter = 0 m: must be > 0"]),
    ("Line", {}, {"sections": 0}, ["sections = 0: must be >= 1"]),
    ("Volume", {"volume": -2e-6, "bulk_modulus": 0.0}, {}, ["volume = -2e-06 m3", "bulk_modulus = 0 Pa"]),
    ("Cylinder", {"mass": 0.0}, {}, ["mass = 0 kg: must be > 0"]),
    ("Servovalve", {"rated_current": -0.01}, {}, ["rated_current = -0.01 A: must be > 0"]),
])
def test_a_non_physical_parameter_fails_initialisation_naming_parameter_and_value(fmu_dir, fmu, reals, integers,
                                                                                  expected):
    inst = Instance(fmu_dir / f"{fmu}.fmu")
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        inst.start(reals, integers)
    errors = "\n".join(inst.log)
    for text in expected:
        assert text in errors


def test_line_answers_a_wrong_step_with_the_step_it_needs(fmu_dir):
    inst = Instance(fmu_dir / "Line.fmu")
    inst.start()
    needed = inst.fmu.getReal([inst.vr["communication_step"]])[0]
    assert needed == pytest.approx(0.254 / (4 * math.sqrt(1.5e5 * 6894.757293168361 / 833.5778238997027)))
    with pytest.raises(FMICallException, match="fmi2DoStep"):  # longer than the wave travel time, 228 us
        inst.fmu.doStep(0.0, 3e-4)
    assert f"needs, {needed:.9g} s" in inst.log[-1] and "set the master's step" in inst.log[-1]


def test_line_accepts_a_step_rounded_to_whole_nanoseconds(fmu_dir):
    inst = Instance(fmu_dir / "Line.fmu")
    inst.start()
    needed = inst.fmu.getReal([inst.vr["communication_step"]])[0]
    rounded = round(needed * 1e9) * 1e-9
    assert rounded != needed
    for n in range(10):
        inst.fmu.doStep(n * rounded, rounded)


@pytest.mark.parametrize("name", sorted(SLAVES))
def test_only_fixed_step_components_refuse_a_variable_step(fmu_dir, name):
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    fixed = any(v.name == "time_step" for v in md.modelVariables)
    assert md.coSimulation.canHandleVariableCommunicationStepSize is (not fixed)
    assert fixed == (name in ("Line", "Volume"))


def test_outputs_in_initialisation_mode_follow_the_parameters_and_inputs(fmu_dir):
    # FMI 2.0 lets a master read outputs in initialisation mode (libcosim does, to propagate start
    # values); they come from the parameters and inputs set so far, and keep following them.
    line = Instance(fmu_dir / "Line.fmu")
    line.fmu.setupExperiment(startTime=0.0)
    line.fmu.enterInitializationMode()
    assert line.fmu.getReal([line.vr["a.c"]]) == [0.0]
    line.fmu.setReal([line.vr["initial_pressure"]], [1e6])
    assert line.fmu.getReal([line.vr["a.c"], line.vr["b.c"]]) == [1e6, 1e6]
    line.fmu.exitInitializationMode()
    assert line.fmu.getReal([line.vr["a.c"]]) == [1e6]
    signal = Instance(fmu_dir / "SignalSource.fmu")
    signal.fmu.setupExperiment(startTime=0.0)
    signal.fmu.setReal([signal.vr["offset"], signal.vr["amplitude"]], [0.25, 1.0])
    signal.fmu.enterInitializationMode()
    assert signal.fmu.getReal([signal.vr["y"]]) == [1.25]  # a step at t = 0 (the default kind)
    # a Q-type port: q = (c - p)/Zc from the wave set, before initialisation ends
    cylinder = Instance(fmu_dir / "Cylinder.fmu")
    cylinder.fmu.setupExperiment(startTime=0.0)
    cylinder.fmu.enterInitializationMode()
    cylinder.fmu.setReal([cylinder.vr["A.c"], cylinder.vr["A.Zc"]], [2e5, 1e9])
    p, q = cylinder.fmu.getReal([cylinder.vr["A.p"], cylinder.vr["A.q"]])
    assert q == pytest.approx((2e5 - p) / 1e9, rel=1e-12, abs=1e-18)
    cylinder.fmu.exitInitializationMode()
    assert cylinder.fmu.getReal([cylinder.vr["A.p"], cylinder.vr["A.q"]]) == [p, q]


def test_a_failed_instance_is_freed_once_and_safely(fmu_dir):
    """A parameter rejected at fmi2ExitInitializationMode is fmi2Error, after which the instance
    may be freed: its slave lives until fmi2FreeInstance and is released exactly once then.
    (pythonfmu 0.7.0's own binary returned fmi2Fatal, released the slave at the failure and again
    when freed, which corrupted the interpreter's heap; the orchestrator keeps that workaround
    only for FMUs built with that binary.)"""
    import gc

    from orchestrator.core import fmu_backend, runner
    from orchestrator.core.errors import InitializationFailed

    def live_slaves() -> int:
        gc.collect()
        return sum(1 for o in gc.get_objects()
                   if str(type(o).__module__).endswith("line_slave") and type(o).__name__ == "Line")

    before = live_slaves()
    inst = Instance(fmu_dir / "Line.fmu")
    assert live_slaves() == before + 1
    with pytest.raises(FMICallException) as info:
        inst.start({"length": -1.0})
    assert info.value.status == 3  # fmi2Error
    assert any("parameter length = -1 m: must be > 0" in line for line in inst.log), inst.log
    assert live_slaves() == before + 1  # still there, until freed
    inst.fmu.freeInstance()
    assert live_slaves() == before

    system = runner.load(ROOT / "scenarios" / "step_response.yaml", build=False)
    line = fmu_backend.FmuBackend().instantiate(system.instances["line_a"])
    line.set_parameters({"length": -1.0})
    line.enter_initialization(0.0, 0.1)
    with pytest.raises(InitializationFailed):
        line.initialize()
    assert line._instantiated and not line._stock_binary
    line.close()  # frees it
    assert not line._instantiated and live_slaves() == before


def test_many_instances_of_one_fmu_in_one_process(fmu_dir):
    """pythonfmu 0.7.0 frees a slave module's globals after one instance unless
    fmus/_component.keep_module_alive compensates; 30 instances, created and freed, must work."""
    instances = []
    for i in range(30):
        inst = Instance(fmu_dir / "Cylinder.fmu", name=f"c{i}")
        inst.start({"mass": 10.0 + i})
        instances.append(inst)
        if i % 3 == 0:
            inst.fmu.terminate()
            inst.fmu.freeInstance()
            instances.pop()
    for inst in instances:
        inst.fmu.doStep(0.0, 1e-4)


def _imports(folder: Path) -> set[str]:
    found = set()
    for path in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module.split(".")[0])
    return found


def test_layers_stay_clean():
    """models/ is plain physics; the orchestrator reaches the FMUs only through FMPy."""
    assert not _imports(ROOT / "models") & {"fmpy", "pythonfmu", "fmus", "orchestrator"}
    assert not _imports(ROOT / "orchestrator") & {"pythonfmu", "fmus"}
    assert not _imports(ROOT / "fmus") & {"fmpy", "orchestrator"}
