"""The FMUs in FMI hosts that are not Python, with nothing set in the environment (``env -i``):
the FMI Compliance Checker, Reference-FMUs' fmusim and OpenModelica's OMSimulator
(../shared/hosts/, built from their upstream sources), and a Python host that has its own
``models`` package.

Each FMU runs its default experiment (a whole number of its steps); the system FMU of the step
response runs in fmusim and gives orchestrate run's piston velocity (tests/test_container.py runs
it in OMSimulator and fmuCheck); a rejected parameter is a logged message, a non-zero exit and no
crash.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import ROOT, SCENARIOS, SHARED, not_shared
from fmus import SLAVES

HOSTS = SHARED / "hosts"
FMUCHECK = HOSTS / "fmuCheck.linux64"
FMUSIM = HOSTS / "fmusim"
EMPTY = {"PATH": "/usr/bin:/bin"}
"""The environment of a foreign host: nothing of this Python's."""


def _runs(host: Path) -> bool:
    if not host.is_file():
        return False
    done = subprocess.run(["ldd", str(host)], capture_output=True, text=True)
    return "not found" not in done.stdout


def needs(host: Path):
    return pytest.mark.skipif(not _runs(host), reason=not_shared(host) or f"{host} misses a library (ldd {host}; "
                                                                           f"see {HOSTS / 'README.md'})")


def default_experiment(fmu: Path) -> tuple[float, float]:
    experiment = read_model_description(str(fmu)).defaultExperiment
    return float(experiment.stepSize), float(experiment.stopTime)


@needs(FMUCHECK)
@pytest.mark.parametrize("name", sorted(SLAVES))
def test_the_compliance_checker_runs_every_fmu_with_nothing_set(name, fmu_dir, tmp_path):
    fmu = fmu_dir / f"{name}.fmu"
    step, stop = default_experiment(fmu)
    assert abs(stop / step - round(stop / step)) < 1e-9  # the default experiment is whole steps
    done = subprocess.run([str(FMUCHECK), "-k", "cs", "-l", "4", "-h", repr(step), "-s", repr(stop), "-o",
                           str(tmp_path / "out.csv"), str(fmu)], env=EMPTY, cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text[-3000:]
    assert "[ERROR]" not in text and "[FATAL]" not in text, text[-3000:]
    assert "Simulation finished successfully" in text, text[-3000:]
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    # fmuCheck adds the step up (t += h) and may take one step more than stop/step
    assert len(rows) - 1 in (round(stop / step), round(stop / step) + 1) and np.all(np.isfinite(rows))


@needs(FMUSIM)
@pytest.mark.parametrize("name", sorted(SLAVES))
def test_fmusim_runs_every_fmu_with_nothing_set(name, fmu_dir, tmp_path):
    fmu = fmu_dir / f"{name}.fmu"
    step, stop = default_experiment(fmu)
    done = subprocess.run([str(FMUSIM), "--interface-type", "cs", "--logging-on", "--output-file",
                           str(tmp_path / "out.csv"), str(fmu)], env=EMPTY, cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and "[Error]" not in text and "[Fatal]" not in text, text[-3000:]
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    assert rows[-1, 0] == pytest.approx(stop, rel=1e-12) and np.all(np.isfinite(rows))


@needs(FMUSIM)
def test_fmusim_says_which_parameter_it_rejects_and_exits_without_a_crash(fmu_dir, tmp_path):
    done = subprocess.run([str(FMUSIM), "--interface-type", "cs", "--logging-on", "--start-value", "sections", "0",
                           str(fmu_dir / "Line.fmu")], env=EMPTY, cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode not in (0, -6, -11, 134, 139), text  # refused, not crashed
    assert "parameter sections = 0: must be >= 1" in text, text


@needs(FMUSIM)
def test_the_system_fmu_in_fmusim_gives_orchestrate_runs_velocity(fmu_dir, tmp_path):
    fmu = tmp_path / "servo.fmu"
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(SCENARIOS / "step_response.yaml"),
                          "--out", str(tmp_path / "run")], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    export = subprocess.run([sys.executable, "-m", "orchestrator.cli", "export-fmu",
                             str(SCENARIOS / "step_response.yaml"), "-o", str(fmu)], cwd=ROOT, capture_output=True,
                            text=True, timeout=600)
    assert export.returncode == 0, export.stderr
    step, stop = default_experiment(fmu)
    assert abs(stop / step - round(stop / step)) < 1e-9
    done = subprocess.run([str(FMUSIM), "--interface-type", "cs", "--logging-on", "--output-file",
                           str(tmp_path / "out.csv"), str(fmu)], env=EMPTY, cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0 and "[Error]" not in done.stdout + done.stderr, (done.stdout + done.stderr)[-3000:]
    names = open(tmp_path / "out.csv").readline().strip().replace('"', "").split(",")
    sim = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1)
    ours = np.genfromtxt(tmp_path / "run" / "results.csv", delimiter=",", names=True)
    v, n = sim[:, names.index("cylinder.v")], len(ours["cylinderv"])
    # It runs the FMU's default experiment, a multiple of 500 steps from the run's stop time on.
    assert len(v) == round(stop / step) + 1 >= n and sim[-1, 0] == pytest.approx(stop, rel=1e-12)
    np.testing.assert_allclose(sim[:n, 0], ours["time"], rtol=1e-12, atol=0)
    np.testing.assert_allclose(v[:n], ours["cylinderv"], rtol=1e-12, atol=1e-12 * np.max(np.abs(ours["cylinderv"])))


HOST_WITH_ITS_OWN_MODELS = """
import sys
sys.path.insert(0, sys.argv[2])
import models, fmus  # the host's own packages of these names
assert models.HOST and fmus.HOST
from fmpy import simulate_fmu
result = simulate_fmu(sys.argv[1], start_values={"sections": 4}, output=["a.c", "b.c"])
assert len(result) == 176 and models.HOST and "Line" not in dir(models)
print("stepped", len(result))
"""


def test_a_python_host_with_its_own_models_package_loads_the_line(fmu_dir, tmp_path):
    """The FMU's packages are imported under a name of their own: a host's ``models`` and
    ``fmus`` stay what they are, and the FMU still finds its own."""
    for package in ("models", "fmus"):
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("HOST = True\n")
    done = subprocess.run([sys.executable, "-c", HOST_WITH_ITS_OWN_MODELS, str(fmu_dir / "Line.fmu"), str(tmp_path)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "stepped 176" in done.stdout, done.stderr[-3000:]


OMSIMULATOR = HOSTS / "omsimulator" / "OMSimulator"


@needs(OMSIMULATOR)
@pytest.mark.parametrize("name", sorted(SLAVES))
def test_omsimulator_runs_every_fmu_alone_with_nothing_set(name, fmu_dir, tmp_path):
    # OpenModelica's OMSimulator 3.0 with its own defaults: the FMU's default experiment and step
    fmu = fmu_dir / f"{name}.fmu"
    step, stop = default_experiment(fmu)
    done = subprocess.run([str(OMSIMULATOR), str(fmu), "--resultFile=out.csv"], env=EMPTY, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    assert done.returncode == 0 and not [x for x in text.splitlines() if x.startswith("error")], text[-3000:]
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    assert rows[-1, 0] == pytest.approx(stop, rel=1e-9) and np.all(np.isfinite(rows))
