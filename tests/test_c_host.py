"""The Line and Cylinder FMUs outside any Python process: a C host (tests/c_host/fmi2_host.c) agrees
with FMPy.

The host is compiled here with the system ``cc`` against the FMI 2.0 headers FMPy ships, and runs
each FMU with nothing set in its environment (``env -i``): the FMUs' binary (the project's,
fmus/native/servo_fmi2.c) loads the Python recorded in the FMU, or the one ``SERVO_LINE_PYTHON``
names. The same scenario then runs in FMPy in this process, and every output at every
communication point must agree.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import fmi_value
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

pytestmark = pytest.mark.skipif(not (sys.platform.startswith("linux") and sys.maxsize > 2**32),
                                reason="the C host loads the FMUs' linux64 binaries")

HOST_SOURCE = Path(__file__).resolve().parent / "c_host" / "fmi2_host.c"
REL_TOL = 1e-12
"""Host and FMPy must agree to this fraction of each output's largest magnitude (they agree to
the bit: same interpreter, same numpy, same model code)."""


def _dependency_path() -> str:
    """The folder numpy is installed in."""
    return str(Path(np.__file__).resolve().parents[1])


def host_environment(**changes: str | None) -> dict[str, str]:
    """The environment of the C host: nothing, as ``env -i`` gives (``changes`` adds variables).
    Nothing is inherited from this Python process, so the host's run shows what a foreign tool
    needs: nothing."""
    return {key: value for key, value in changes.items() if value is not None}


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    """The compiled C host (the test is skipped when there is no C compiler)."""
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler ('cc') on PATH to build the C FMI host")
    import fmpy

    include = Path(fmpy.__file__).parent / "c-code"
    assert (include / "fmi2FunctionTypes.h").is_file(), f"FMPy ships no FMI 2.0 headers in {include}"
    binary = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    done = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-O2", "-I", str(include),
                           "-o", str(binary), str(HOST_SOURCE), "-ldl"], check=False, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, f"the C host does not compile:\n{done.stderr}"
    assert done.stderr.strip() == "", f"the C host compiles with warnings:\n{done.stderr}"
    assert binary.read_bytes()[:4] == b"\x7fELF"
    return binary


@pytest.fixture(scope="module")
def unzipped(fmu_dir, tmp_path_factory) -> dict[str, Path]:
    """Line.fmu and Cylinder.fmu, unzipped (copied out of build/fmus at once)."""
    root = tmp_path_factory.mktemp("fmus")
    folders = {}
    for name in ("Line", "Cylinder"):
        folder = root / name
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
            z.extractall(folder)
        folders[name] = folder
    return folders


class Scenario:
    """One FMU, its parameters and constant inputs (by variable name) and the outputs compared."""

    def __init__(self, folder: Path, step: float, n_steps: int, parameters: dict, inputs: dict, outputs: list[str]):
        self.folder = folder
        self.md = read_model_description(str(folder))
        self.identifier = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.step, self.n_steps = step, n_steps
        self.parameters, self.inputs, self.outputs = parameters, inputs, outputs

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def typed_parameters(self):
        for name, value in self.parameters.items():
            yield self.variables[name].type, self.vr(name), fmi_value(self.folder, name, value)

    # --- the C host -----------------------------------------------------------------------------
    def spec(self) -> str:
        lines = ["# written by tests/test_c_host.py"]
        for kind, vr, value in self.typed_parameters():
            text = repr(float(value)) if kind == "Real" else str(value)
            lines.append(f"{kind.lower()} {vr} {text}")
        lines += [f"input {self.vr(name)} {float(value)!r}" for name, value in self.inputs.items()]
        lines += [f"output {self.vr(name)}" for name in self.outputs]
        return "\n".join(lines) + "\n"

    def run_host(self, host: Path, workdir: Path, options: tuple[str, ...] = (), **env_changes
                 ) -> subprocess.CompletedProcess:
        spec = workdir / f"{self.identifier}.spec"
        spec.write_text(self.spec())
        return subprocess.run([str(host), *options, str(self.folder), self.identifier, self.md.guid, repr(self.step),
                               str(self.n_steps), str(spec)], check=False, capture_output=True, text=True, timeout=120,
                              env=host_environment(**env_changes), cwd=workdir)

    # --- FMPy -------------------------------------------------------------------------------------
    def instantiate(self) -> FMU2Slave:
        slave = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.folder), modelIdentifier=self.identifier,
                          instanceName=self.identifier)
        slave.instantiate(loggingOn=True)  # as the C host
        for kind, vr, value in self.typed_parameters():
            {"Real": slave.setReal, "Integer": slave.setInteger, "String": slave.setString}[kind]([vr], [value])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        return slave

    def run_fmpy(self) -> np.ndarray:
        slave = self.instantiate()
        inputs = [self.vr(name) for name in self.inputs]
        values = [float(v) for v in self.inputs.values()]
        outputs = [self.vr(name) for name in self.outputs]
        slave.setReal(inputs, values)
        slave.exitInitializationMode()
        rows = [[0.0] + slave.getReal(outputs)]
        for k in range(self.n_steps):  # the host's sequence and time arithmetic
            slave.setReal(inputs, values)
            slave.doStep(currentCommunicationPoint=0.0 + k * self.step, communicationStepSize=self.step)
            rows.append([0.0 + (k + 1) * self.step] + slave.getReal(outputs))
        slave.terminate()
        slave.freeInstance()
        return np.array(rows)


def run_both(scenario: Scenario, host: Path, workdir: Path) -> tuple[np.ndarray, np.ndarray]:
    done = scenario.run_host(host, workdir)
    assert done.returncode == 0, f"C host failed ({done.returncode}):\n{done.stderr}"
    header = done.stdout.splitlines()[0]
    # The outputs come from the compiled host's own process, not from a Python executable.
    assert header.startswith("# fmi2_host: executable "), header
    executable = Path(header.split("executable ", 1)[1].rsplit(", FMU", 1)[0])
    assert executable == host.resolve() and "python" not in executable.name.lower()
    assert executable.read_bytes()[:4] == b"\x7fELF"
    c_rows = np.loadtxt(done.stdout.splitlines(), comments="#", ndmin=2)
    py_rows = scenario.run_fmpy()
    assert c_rows.shape == py_rows.shape == (scenario.n_steps + 1, len(scenario.outputs) + 1)
    return c_rows, py_rows


def assert_agree(c_rows: np.ndarray, py_rows: np.ndarray, names: list[str]) -> float:
    """Every column within REL_TOL of its largest magnitude; return the largest relative difference."""
    worst = 0.0
    for j, name in enumerate(["time"] + names):
        scale = max(np.max(np.abs(py_rows[:, j])), np.finfo(float).tiny)
        difference = np.max(np.abs(c_rows[:, j] - py_rows[:, j])) / scale
        assert difference <= REL_TOL, f"{name}: C host and FMPy differ by {difference:.3g} of max |{name}|"
        worst = max(worst, difference)
    print(f"C host vs FMPy: largest difference {worst:.3g} (relative), "
          f"bit-identical: {np.array_equal(c_rows, py_rows)}")
    return worst


LINE_OUTPUTS = ["a.c", "a.Zc", "b.c", "b.Zc"]
LINE_PARAMETERS = {"length": 0.254, "sections": 4, "friction": "steady"}  # the 10-inch line, 4 sections
# end a: a 1 MPa pressure step with some outflow; end b: blocked (q = 0) at 0.5 MPa
LINE_INPUTS = {"a.p": 1.0e6, "a.q": 2.0e-5, "b.p": 5.0e5, "b.q": 0.0}


def line_step(folder: Path) -> float:
    """The line's communication_step, from the FMU (checked against L/(N c0) of its defaults)."""
    probe = Scenario(folder, 0.0, 0, LINE_PARAMETERS, {}, [])
    slave = probe.instantiate()
    step = slave.getReal([probe.vr("communication_step")])[0]
    slave.exitInitializationMode()  # FMI 2.0 terminates an instance once initialisation has ended
    slave.terminate()
    slave.freeInstance()
    beta, rho = (float(probe.variables[n].start) for n in ("bulk_modulus", "density"))
    assert step == pytest.approx(0.254 / (4 * np.sqrt(beta / rho)), rel=1e-12)
    return step


def test_line_fmu_in_the_c_host_agrees_with_fmpy(host, unzipped, tmp_path):
    step = line_step(unzipped["Line"])
    assert step == pytest.approx(57.0e-6, rel=1e-3)
    scenario = Scenario(unzipped["Line"], step, 200, LINE_PARAMETERS, LINE_INPUTS, LINE_OUTPUTS)
    c_rows, py_rows = run_both(scenario, host, tmp_path)
    assert_agree(c_rows, py_rows, LINE_OUTPUTS)
    a_c, b_c = c_rows[:, 1], c_rows[:, 3]
    # not a trivial run: the 1 MPa at a shows in the wave leaving b after N - 1 = 3 steps, not before
    assert abs(b_c[2]) < 1e3 and b_c[3] > 4e5 and a_c[-1] > 4e5


CYLINDER_OUTPUTS = ["A.p", "A.q", "B.p", "B.q", "x", "v"]
ZC = 29333800280.606449  # [Pa s/m^3] a 10-inch line's impedance seen at its ends
CYLINDER_INPUTS = {"A.c": 3.0e6, "A.Zc": ZC, "B.c": 1.0e6, "B.Zc": ZC}


def test_cylinder_fmu_in_the_c_host_agrees_with_fmpy(host, unzipped, tmp_path):
    scenario = Scenario(unzipped["Cylinder"], 57.0e-6, 2000, {"viscous_friction": 20.0}, CYLINDER_INPUTS,
                        CYLINDER_OUTPUTS)
    c_rows, py_rows = run_both(scenario, host, tmp_path)
    assert_agree(c_rows, py_rows, CYLINDER_OUTPUTS)
    x, v = c_rows[:, 5], c_rows[:, 6]
    assert v[-1] > 0.01 and np.all(np.diff(x) >= 0) and 0 < x[-1] < 0.0381  # driven towards B, short of the stop


def test_c_host_loads_the_python_servo_line_python_names(host, unzipped, tmp_path):
    """SERVO_LINE_PYTHON chooses the Python (here this interpreter: the same results); one that is
    not a Python makes fmi2Instantiate return NULL with a message that says what to set."""
    scenario = Scenario(unzipped["Line"], line_step(unzipped["Line"]), 20, LINE_PARAMETERS, LINE_INPUTS, LINE_OUTPUTS)
    done = scenario.run_host(host, tmp_path, SERVO_LINE_PYTHON=sys.executable)
    assert done.returncode == 0, done.stderr
    assert np.array_equal(np.loadtxt(done.stdout.splitlines(), comments="#", ndmin=2), scenario.run_fmpy())
    done = scenario.run_host(host, tmp_path, SERVO_LINE_PYTHON="/bin/false")
    assert done.returncode == 1, done.stderr
    assert "no usable Python: SERVO_LINE_PYTHON=/bin/false is not a Python 3 interpreter" in done.stderr, done.stderr
    assert "set SERVO_LINE_PYTHON to such a Python interpreter" in done.stderr
    assert "fmi2Instantiate of Line failed" in done.stderr


def test_c_host_takes_numpy_from_pythonpath(host, unzipped, tmp_path):
    """The interpreter the FMU starts honours PYTHONPATH, ahead of the site-packages it was built
    with: a decoy numpy there is the one the line model imports, and the host reports the failed
    fmi2Instantiate with the FMU's message."""
    decoy = tmp_path / "decoy" / "numpy"
    decoy.mkdir(parents=True)
    (decoy / "__init__.py").write_text("raise ImportError('decoy numpy from PYTHONPATH')\n")
    scenario = Scenario(unzipped["Line"], 57.0e-6, 1, LINE_PARAMETERS, LINE_INPUTS, LINE_OUTPUTS)
    done = scenario.run_host(host, tmp_path, PYTHONPATH=os.pathsep.join([str(decoy.parent), _dependency_path()]))
    assert done.returncode == 1
    assert "decoy numpy from PYTHONPATH" in done.stderr and "fmi2Instantiate of Line failed" in done.stderr


def test_the_c_hosts_timing_mode_steps_as_its_rows_do(host, unzipped, tmp_path):
    """``--time`` runs the same sequence and writes no row but the last: its instantiation time and
    cost per step are finite and positive (no speed is asserted), and the row is FMPy's last."""
    n = 500
    scenario = Scenario(unzipped["Line"], line_step(unzipped["Line"]), n, LINE_PARAMETERS, LINE_INPUTS, LINE_OUTPUTS)
    done = scenario.run_host(host, tmp_path, options=("--time",))
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) == 4 and lines[0].startswith("# fmi2_host: executable "), done.stdout
    instantiation = re.fullmatch(r"# instantiation (\S+) s \(fmi2Instantiate to fmi2ExitInitializationMode\)",
                                 lines[1])
    cost = re.fullmatch(rf"# {n} steps in (\S+) s: (\S+) us/step \(fmi2SetReal of 4 inputs, fmi2DoStep, "
                        r"fmi2GetReal of 4 outputs\)", lines[2])
    assert instantiation and cost, done.stdout
    first, wall, per_step = float(instantiation.group(1)), float(cost.group(1)), float(cost.group(2))
    assert all(math.isfinite(x) and x > 0 for x in (first, wall, per_step))
    assert per_step == pytest.approx(wall / n * 1e6, rel=1e-5)
    last = np.array([float(x) for x in lines[3].split()])
    assert np.array_equal(last, scenario.run_fmpy()[-1])
    assert last[0] == pytest.approx(n * scenario.step) and last[3] > 4e5  # the line has moved on


def test_the_c_hosts_usage_names_the_timing_mode(host):
    done = subprocess.run([str(host), "--time"], check=False, capture_output=True, text=True, timeout=60, env={})
    assert done.returncode == 2 and "usage:" in done.stderr and "[--time] FMU_DIR" in done.stderr


CALL_ORDER_SOURCE = HOST_SOURCE.parent / "call_order.c"
STATES = ("instantiated", "initialization mode", "step complete", "step failed", "terminated", "error")


def test_every_fmi_function_in_every_state_answers_as_fmi_2_says(unzipped, tmp_path):
    """tests/c_host/call_order.c: each of the 31 FMI 2.0 co-simulation functions in each of six
    states (186 pairs), in a new Line instance each, with nothing in the environment: out of
    order fmi2Error with a message, in order what it means; every function with a NULL instance
    fmi2Error; after a refused step fmi2LastSuccessfulTime and fmi2Terminated answer. No crash."""
    import fmpy

    binary = tmp_path / "call_order"
    done = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-O2", "-I",
                           str(Path(fmpy.__file__).parent / "c-code"), "-o", str(binary), str(CALL_ORDER_SOURCE),
                           "-ldl"], check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stderr.strip() == "", done.stderr
    line = Scenario(unzipped["Line"], 0.0, 0, {}, {}, [])
    args = [str(unzipped["Line"]), line.identifier, line.md.guid,
            *(str(line.vr(name)) for name in ("communication_step", "sections", "a.p"))]
    done = subprocess.run([str(binary), *args], check=False, capture_output=True, text=True, timeout=300,
                          env=host_environment())
    lines = done.stdout.splitlines()
    assert done.returncode == 0, "\n".join(line for line in lines if "MISMATCH" in line) + done.stderr[-2000:]
    assert lines[-1] == "pairs 186, mismatches 0, null-instance calls 0 wrong", lines[-1]
    pairs = [line for line in lines[:-1] if not line.startswith("after")]
    assert len(pairs) == 186 and all(any(f" {state}: " in p for state in STATES) for p in pairs)
    assert "fmi2DoStep step failed: fmi2Error (expected fmi2Error)" in pairs
    assert "fmi2GetRealStatus step failed: fmi2OK (expected fmi2OK)" in pairs
