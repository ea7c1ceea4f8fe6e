"""FMU state through FMPy: get, set, free, serialise and deserialise, for every FMU, and a rollback
of a whole co-simulation. Everything is compared with ``==``: a restored FMU must repeat its
steps bit for bit, whatever its internal state (line nodes and friction terms, integrator states,
the stick-slip mode, controller memory, the noise generator)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import SCENARIOS, fmi_value
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from test_fmus import Instance

from fmus import SLAVES
from orchestrator.core import master, runner
from orchestrator.core.fmu_backend import FmuBackend

SAVE_AT = 30
"""Steps before the state is saved ..."""
REPEAT = 60
"""... and steps compared after it."""


def wave(n: int, mean: float, amplitude: float, period: float, phase: float = 0.0) -> float:
    """An input varying with the step number ``n`` (period in steps)."""
    return mean + amplitude * math.sin(2 * math.pi * n / period + phase)


@dataclasses.dataclass
class Case:
    """One FMU with its parameters, its step and its inputs as functions of the step number."""

    fmu: str
    parameters: dict = dataclasses.field(default_factory=dict)
    inputs: dict = dataclasses.field(default_factory=dict)
    step: float | None = None
    """[s] ``None``: the FMU's ``communication_step``."""
    shows: object = None
    """A check that the compared steps exercise what the case is about (outputs -> bool)."""


def _moving_and_stuck(out):
    return np.any(out["v"] == 0) and np.any(out["v"] != 0) and np.any(np.diff(np.sign(out["v"])) != 0)


CASES = {
    "Line-steady": Case("Line", {"sections": 6}, {
        "a.p": lambda n: wave(n, 2e6, 1e6, 11), "a.q": lambda n: wave(n, 1e-5, 2e-5, 7),
        "b.p": lambda n: wave(n, 1e6, 5e5, 13), "b.q": lambda n: wave(n, 0.0, 1e-5, 5)}),
    "Line-unsteady": Case("Line", {"sections": 6, "friction": "unsteady"}, {
        "a.p": lambda n: wave(n, 2e6, 1e6, 11), "a.q": lambda n: wave(n, 1e-5, 2e-5, 7),
        "b.p": lambda n: wave(n, 1e6, 5e5, 13), "b.q": lambda n: wave(n, 0.0, 1e-5, 5)}),
    "Line-one-section": Case("Line", {"sections": 1, "friction": "none"}, {
        "a.p": lambda n: wave(n, 2e6, 1e6, 11), "b.q": lambda n: wave(n, 0.0, 1e-5, 5)}),
    "Volume": Case("Volume", {}, {
        "a.p": lambda n: wave(n, 2e6, 1e6, 11), "a.q": lambda n: wave(n, 1e-5, 2e-5, 7),
        "b.p": lambda n: wave(n, 1e6, 5e5, 13), "b.q": lambda n: wave(n, 0.0, 1e-5, 5)}),
    "Servovalve-port-volumes": Case("Servovalve", {}, {
        "i": lambda n: wave(n, 0.0, 8e-3, 23), "A.c": lambda n: wave(n, 1.5e6, 1e6, 9),
        "B.c": lambda n: wave(n, 1.5e6, 1e6, 9, 2.0)}, 1e-4),
    "Servovalve-algebraic-ports": Case("Servovalve", {"port_volume_A": 0.0, "port_volume_B": 0.0}, {
        "i": lambda n: wave(n, 0.0, 8e-3, 23), "A.c": lambda n: wave(n, 1.5e6, 1e6, 9),
        "B.c": lambda n: wave(n, 1.5e6, 1e6, 9, 2.0)}, 1e-4),
    "Servovalve-second-order-spool": Case("Servovalve", {"spool_dynamics": "second_order", "spool_damping": 0.2,
                                                        "hysteresis": 1e-3}, {
        "i": lambda n: wave(n, 0.0, 30e-3, 80), "A.c": lambda n: wave(n, 1.5e6, 1e6, 9),
        "B.c": lambda n: wave(n, 1.5e6, 1e6, 9, 2.0)}, 1e-4,  # at the stop (the rated position) and off it
        lambda out: np.any(np.abs(out["x_v"]) == 6.096e-4) and np.any(np.abs(out["x_v"]) < 6.096e-4)),
    "Cylinder-stick-slip": Case("Cylinder", {}, {
        "A.c": lambda n: wave(n, 1e6, 2e5, 20), "B.c": lambda n: 1e6,
        "F_ext": lambda n: wave(n, 0.0, 5.0, 13)}, 1e-4, _moving_and_stuck),
    "Cylinder-end-stop": Case("Cylinder", {"stroke": 8e-5}, {
        "A.c": lambda n: wave(n, 2e6, 1.8e6, 50), "B.c": lambda n: 2e6}, 2e-4,
        lambda out: np.any(out["x"] == 8e-5 / 2) and np.any(out["x"] < 8e-5 / 2)),
    "SignalSource-sine": Case("SignalSource", {"kind": "sine", "frequency": 150.0}, {}, 1e-4),
    "SignalSource-trapezoid": Case("SignalSource", {"kind": "trapezoid", "start_time": 3e-3, "rise_time": 1e-3,
                                                    "hold_time": 1e-3, "fall_time": 1e-3}, {}, 1e-4),
    "PressureSource": Case("PressureSource", {"start_time": 4e-3}, {
        "port.c": lambda n: wave(n, 2e6, 1.5e6, 17)}, 1e-4),
    "FlowSource": Case("FlowSource", {"flow": 2e-5, "start_time": 4e-3}, {
        "port.c": lambda n: wave(n, 2e6, 1.5e6, 17)}, 1e-4),
    "PIDController-noise": Case("PIDController", {"Kp": 0.2, "Ki": 40.0, "Kd": 1e-4, "noise_std": 1e-3,
                                                  "noise_seed": 7}, {
        "reference": lambda n: 0.02, "measurement": lambda n: wave(n, 0.01, 0.01, 31)}, 57e-6),
    "PIDController-positional": Case("PIDController", {"Kp": 0.2, "Ki": 40.0, "form": "positional",
                                                       "proportional_on": "error"}, {
        "reference": lambda n: 0.02, "measurement": lambda n: wave(n, 0.01, 0.01, 31)}, 57e-6),
    "VSSController-noise": Case("VSSController", {"order": 3, "c1": 400.0, "c2": 40.0, "alpha1": 0.5,
                                                  "beta1": 0.2, "delta0": 1e-3, "noise_std": 1e-3,
                                                  "noise_seed": 3}, {
        "reference": lambda n: 0.02, "measurement": lambda n: wave(n, 0.01, 0.01, 31)}, 57e-6),
}


class Fmu:
    """One instance of a built FMU, initialised with a case's parameters, stepped by number."""

    def __init__(self, folder: Path, case: Case, name: str = "inst"):
        """``folder``: the unzipped FMU."""
        self.md = read_model_description(str(folder / "modelDescription.xml"))
        self.case = case
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(folder),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for key, value in case.parameters.items():
            vr = [self.vars[key].valueReference]
            {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
             "String": self.fmu.setString}[self.vars[key].type](vr, [fmi_value(folder, key, value)])
        self.fmu.exitInitializationMode()
        self.h = case.step or self.real(["communication_step"])[0]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]

    def real(self, names):
        return self.fmu.getReal([self.vars[n].valueReference for n in names])

    def step(self, n: int) -> list[float]:
        """Set the inputs of step ``n``, step from ``n h`` and return the outputs."""
        for name, value in self.case.inputs.items():
            self.fmu.setReal([self.vars[name].valueReference], [value(n)])
        self.fmu.doStep(n * self.h, self.h)
        return self.real(self.outputs)

    def run(self, start: int, stop: int) -> list[list[float]]:
        return [self.step(n) for n in range(start, stop)]

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def serialised(inst: Fmu) -> bytes:
    """The instance's state now, serialised (the state itself freed)."""
    state = inst.fmu.getFMUstate()
    data = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    return data


@pytest.fixture(scope="module")
def unzipped(fmu_dir, tmp_path_factory):
    """Each FMU unzipped once for this module: ``{name: folder}``."""
    root = tmp_path_factory.mktemp("fmus")
    return {name: Path(extract(str(fmu_dir / f"{name}.fmu"), unzipdir=str(root / name))) for name in SLAVES}


@pytest.fixture
def instances(unzipped):
    """Make :class:`Fmu` instances that are freed after the test."""
    made = []

    def make(case: Case, name: str = "inst") -> Fmu:
        made.append(Fmu(unzipped[case.fmu], case, name))
        return made[-1]
    yield make
    for inst in made:
        inst.close()


@pytest.mark.parametrize("name", sorted(SLAVES))
def test_model_description_declares_state_handling(fmu_dir, name):
    cs = read_model_description(str(fmu_dir / f"{name}.fmu")).coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_every_fmu_has_a_case():
    assert {case.fmu for case in CASES.values()} == set(SLAVES)


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_a_restored_state_repeats_the_steps_bit_for_bit(instances, case):
    inst = instances(case)
    inst.run(0, SAVE_AT)
    saved_outputs = inst.real(inst.outputs)
    state = inst.fmu.getFMUstate()
    first = inst.run(SAVE_AT, SAVE_AT + REPEAT)
    later = inst.fmu.getFMUstate()
    assert len({tuple(row) for row in first}) > 1, "the outputs must change over the compared steps"
    if case.shows is not None:
        out = {name: np.array([row[k] for row in first]) for k, name in enumerate(inst.outputs)}
        assert case.shows(out), "the compared steps do not exercise what the case is about"

    inst.fmu.setFMUstate(state)
    assert inst.real(inst.outputs) == saved_outputs
    assert inst.run(SAVE_AT, SAVE_AT + REPEAT) == first
    inst.fmu.setFMUstate(state)  # a state stays valid after it was restored, and after a later one
    assert inst.run(SAVE_AT, SAVE_AT + REPEAT) == first
    inst.fmu.setFMUstate(later)
    assert inst.real(inst.outputs) == first[-1]
    inst.fmu.freeFMUstate(later)
    inst.fmu.setFMUstate(state)
    assert inst.run(SAVE_AT, SAVE_AT + REPEAT) == first
    inst.fmu.freeFMUstate(state)


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_a_serialised_state_continues_in_the_same_and_in_a_fresh_instance(instances, case):
    inst = instances(case)
    inst.run(0, SAVE_AT)
    data = serialised(inst)
    restored = inst.fmu.deSerializeFMUstate(data)
    assert inst.fmu.serializeFMUstate(restored) == data
    first = inst.run(SAVE_AT, SAVE_AT + REPEAT)

    inst.fmu.setFMUstate(restored)
    assert inst.run(SAVE_AT, SAVE_AT + REPEAT) == first
    inst.fmu.freeFMUstate(restored)

    fresh = instances(case, name="fresh")  # initialised with the case's parameters, never stepped
    state = fresh.fmu.deSerializeFMUstate(data)
    fresh.fmu.setFMUstate(state)
    fresh.fmu.freeFMUstate(state)
    assert fresh.run(SAVE_AT, SAVE_AT + REPEAT) == first


def test_a_state_restores_parameters_set_before_it_was_taken(instances):
    """The state is the whole slave: restored into an instance initialised with other parameters,
    it brings its own back (here the stroke, which decides where the piston stops)."""
    case = CASES["Cylinder-end-stop"]
    inst = instances(case)
    inst.run(0, SAVE_AT)
    data = serialised(inst)
    first = inst.run(SAVE_AT, SAVE_AT + REPEAT)
    other = instances(dataclasses.replace(case, parameters={"stroke": 0.02, "mass": 10.0}), name="other")
    state = other.fmu.deSerializeFMUstate(data)
    other.fmu.setFMUstate(state)
    other.fmu.freeFMUstate(state)
    assert other.real(["stroke", "mass"]) == inst.real(["stroke", "mass"])
    assert other.run(SAVE_AT, SAVE_AT + REPEAT) == first


def test_a_state_of_another_fmu_is_refused_naming_both(instances, fmu_dir):
    data = serialised(instances(CASES["Line-steady"], name="line"))
    cylinder = Instance(fmu_dir / "Cylinder.fmu", name="cylinder")  # with its log
    cylinder.start()
    with pytest.raises(FMICallException, match="fmi2DeSerializeFMUstate"):
        cylinder.fmu.deSerializeFMUstate(data)
    assert "not a state of this FMU: a Cylinder state begins" in cylinder.log[-1]
    assert "servo-line FMU state Line" in cylinder.log[-1]
    # Not freed: after fmi2Fatal pythonfmu 0.7.0 has already released the slave's Python objects,
    # and fmi2FreeInstance would release them a second time (a double decrement that corrupts the
    # interpreter's heap later); the instance is left as it is.


@pytest.mark.parametrize("save_at", [4, 300], ids=["before-break-away", "mid-run"])
def test_a_co_simulation_rolled_back_to_a_saved_state_repeats_itself(fmu_dir, save_at):
    """The step response through the orchestrator: save every instance's state after ``save_at``
    steps, run on, restore (from the handles, then from serialised bytes), run on again. The
    continuation equals the run without the interruption too (the save changes nothing)."""
    system = runner.load(SCENARIOS / "step_response.yaml", fmu_dir=fmu_dir, build=False)
    steps = 300
    prepared = master.prepare(system, FmuBackend())
    try:
        head = master.run(dataclasses.replace(prepared, n_steps=save_at))  # stops after save_at steps
        # run() counts time from the system's start: the tail starts where the head stopped
        tail = dataclasses.replace(prepared, system=dataclasses.replace(system, start_time=float(head.time[-1])),
                                   n_steps=steps)
        states = {name: inst.get_state() for name, inst in prepared.instances.items()}
        saved = {name: inst.serialize_state(states[name]) for name, inst in prepared.instances.items()}
        first = master.run(tail)

        for name, inst in prepared.instances.items():
            inst.set_state(states[name])
        again = master.run(tail)
        for name, inst in prepared.instances.items():
            inst.free_state(states[name])
            states[name] = inst.deserialize_state(saved[name])
            inst.set_state(states[name])
            inst.free_state(states[name])
        from_bytes = master.run(tail)
    finally:
        prepared.close()
    assert np.array_equal(again.data, first.data)
    assert np.array_equal(from_bytes.data, first.data)
    v = first["cylinder.v"]
    assert np.ptp(v) > 0
    if save_at < 8:
        assert v[0] == 0 and v[-1] != 0, "the piston breaks away after the save"

    prepared = master.prepare(system, FmuBackend())
    try:
        straight = master.run(dataclasses.replace(prepared, n_steps=save_at + steps))
    finally:
        prepared.close()
    assert np.array_equal(first.data[:, 1:], straight.data[save_at:, 1:])
