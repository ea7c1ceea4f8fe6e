"""``orchestrate export-ssp`` (issue 6, item 1): the exported SSP package runs in two masters we
did not write, libcosim (libcosimpy 0.0.6) and FMPy's SSP support (0.3.32), and reproduces
``orchestrate run``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import SCENARIOS
from test_cli import orchestrate
from test_foreign_hosts import EMPTY, HOSTS as FOREIGN_HOSTS, needs

HOSTS = Path(__file__).resolve().parent / "hosts"


@pytest.fixture(scope="module")
def packages(fmu_dir, tmp_path_factory):
    """The seed system's step response and pulse test, exported, with ``orchestrate run`` of each."""
    from orchestrator.core import runner

    out = tmp_path_factory.mktemp("ssp")
    made = {}
    for name in ("step_response", "pulse_test"):
        path = out / f"{name}.ssp"
        done = orchestrate("export-ssp", SCENARIOS / f"{name}.yaml", "-o", path)
        assert done.returncode == 0, done.stderr
        assert "truncates to whole ns: 57008 ns" in done.stdout and "warning" not in done.stderr
        _, result = runner.simulate(runner.load(SCENARIOS / f"{name}.yaml", build=False))
        made[name] = (path, result)
    return made


def test_package_holds_the_system(packages):
    from fmpy.ssp.ssd import read_ssd  # validates against the SSP 1.0 schema

    path, result = packages["step_response"]
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        info = json.loads(z.read("export.json"))
    assert {"SystemStructure.ssd", "export.json", "resources/Line.fmu", "resources/Cylinder.fmu",
            "resources/Servovalve.fmu", "resources/SignalSource.fmu", "resources/servo-line-export.json"} == names
    ssd = read_ssd(str(path))
    components = {c.name: c for c in ssd.system.elements}
    assert set(components) == {"signal", "valve", "line_a", "line_b", "cylinder"}
    assert len(ssd.system.connections) == 17  # the signal and four TLM connections of four variables each
    line = {p.name: p for p in components["line_a"].parameterBindings[0].parameterValues[0].parameters}
    assert float(line["length"].value) == pytest.approx(0.254) and line["length"].unit == "m"
    assert int(line["sections"].value) == 4
    assert float(line["time_step"].value) == info["step"] == pytest.approx(5.70087712549569e-05, rel=1e-15)
    assert info["steps"] == len(result.time) - 1
    # one parameter set for the whole scenario: a master that applies sets by name needs one name
    assert {values.name for c in components.values() for b in c.parameterBindings
            for values in b.parameterValues} == {"step_response"}


def test_one_section_lines_and_volumes_are_exported_with_a_warning(fmu_dir, tmp_path):
    done = orchestrate("export-ssp", SCENARIOS / "lumped_lines.yaml", "-o", tmp_path / "lumped.ssp")
    assert done.returncode == 0 and "warning: line_a, line_b feed waves through" in done.stderr
    done = orchestrate("export-ssp", SCENARIOS / "step_response.yaml", "-o", tmp_path / "step.zip")
    assert done.returncode == 2 and "-o" in done.stderr and "must end in .ssp" in done.stderr


def _libcosim(package: Path, stop_time: float, out: Path, *refs: str) -> dict:
    done = subprocess.run([sys.executable, HOSTS / "libcosim_run.py", package, str(stop_time), out, *refs],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return dict(np.load(out))


@pytest.mark.parametrize("name", ["step_response", "pulse_test"])
def test_libcosim_reproduces_orchestrate_run(packages, tmp_path, name):
    # libcosim keeps time in integer nanoseconds and truncates the SSD's step: it steps 57 008 ns
    # where orchestrate run steps 57 008.77 ns (the Courant step), 1.35e-5 shorter. The lines keep
    # their own step (the Line FMU accepts a step within 1 ns of it); the valve, cylinder and
    # signal integrate over libcosim's, and its clock falls behind ours by 0.77 ns a step. What
    # that rounding does is measured here with orchestrate run itself at step: 57008 ns: the
    # piston velocity moves by 4.1e-5 of its peak at the same times (pulse test; 0.3e-5 in the
    # step response), and libcosim lies within 1.5 times that of orchestrate run (measured
    # 4.6e-5 and 0.4e-5 of the peak). The position, the integral, within 1e-5 of its peak
    # (measured 8.4e-6 and 3e-8; rounding the step in orchestrate run: 2.6e-6 and 1.5e-8).
    import dataclasses

    from orchestrator.core import runner

    path, result = packages[name]
    stop = float(json.loads(zipfile.ZipFile(path).read("export.json"))["stop_time"])
    got = _libcosim(path, stop, tmp_path / "libcosim.npz", "cylinder.v", "cylinder.x")
    assert len(got["time"]) >= len(result.time) - 2 and got["time_ns"][0] == 0
    assert np.all(np.diff(got["time_ns"]) == 57008)
    system = runner.load(SCENARIOS / f"{name}.yaml", build=False)
    _, rounded = runner.simulate(dataclasses.replace(system, step=57008e-9))
    for ref in ("cylinder.v", "cylinder.x"):
        peak = np.max(np.abs(result[ref]))
        libcosim = np.max(np.abs(got[ref] - np.interp(got["time"], result.time, result[ref]))) / peak
        rounding = np.max(np.abs(rounded[ref] - np.interp(rounded.time, result.time, result[ref]))) / peak
        print(f"{name}: {ref}: libcosim within {libcosim:.2e} of the peak of orchestrate run, which moves by "
              f"{rounding:.2e} when its step is rounded as libcosim's")
        assert libcosim <= (1.5 * rounding + 1e-7 if ref == "cylinder.v" else 1e-5), ref


def _fmpy_loop(package: Path, stop_time: float, step: float) -> tuple[list[str], np.ndarray]:
    """FMPy's SSP support (its SSD reader, instantiate_fmu, do_step) with the one change its
    simulate_ssp needs for this system: connectors start at the FMUs' outputs after
    initialisation, not at 0 (see the test below); and the SSD's parameter bindings passed in
    as FMPy's parameter set (the choices, such as the source's kind, are Integers it sets)."""
    from fmpy import extract
    from fmpy.ssp import simulation as ssp
    from fmpy.ssp.ssd import ParameterSet, find_components, find_connectors, get_connections, read_ssd

    ssd = read_ssd(str(package))
    ssp.add_path(ssd.system)
    components, connections = find_components(ssd.system), get_connections(ssd.system)
    connectors = find_connectors(ssd.system)
    parameters = _fmpy_parameter_set(ssd, ParameterSet)
    unzipped = extract(str(package))
    try:
        for component in components:
            ssp.instantiate_fmu(component, unzipped, 0.0, stop_time, parameters)
        for component in components:
            for connector in component.connectors:
                if connector.kind == "output":
                    connector.value = ssp.get_value(component, connector.name)
        for start, end in connections:
            end.value = start.value
        rows = [[0.0] + [c.value for c in connectors]]
        n = 0
        while n * step < stop_time - 1e-9 * step:
            for component in components:
                ssp.do_step(component, n * step, step)
            for start, end in connections:
                end.value = start.value
            n += 1
            rows.append([n * step] + [c.value for c in connectors])
        for component in components:
            ssp.free_fmu(component)
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    return [c.path for c in connectors], np.array(rows)


def _fmpy_parameter_set(ssd, parameter_set_type):
    parameters = parameter_set_type(name="exported")
    for component in ssd.system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    p.name = f"{component.name}.{p.name}"
                    parameters.parameters.append(p)
    return parameters


@pytest.mark.parametrize("name", ["step_response", "pulse_test"])
def test_fmpy_ssp_reproduces_orchestrate_run(packages, name):
    # Bit for bit, every step; the pulse test's kind: trapezoid reaches the source as its number.
    path, result = packages[name]
    info = json.loads(zipfile.ZipFile(path).read("export.json"))
    names, rows = _fmpy_loop(path, info["stop_time"], info["step"])
    assert len(rows) == len(result.time)
    for ref in ("cylinder.v", "cylinder.x", "valve.A.p", "cylinder.B.p"):
        assert np.array_equal(rows[:, 1 + names.index(ref)], result[ref]), ref


def test_what_fmpy_simulate_ssp_cannot_do(packages):
    # FMPy 0.3.32's simulate_ssp, unchanged: (1) it starts every connector at 0, so the first
    # step gives the valve a wave impedance Zc = 0 on its ports, which it refuses (fmi2Discard);
    # (2) it reads neither the SSD's parameter bindings nor a step (SSP 1.0 has no element for
    # one): the caller passes both. (It cannot set String parameters, "Unsupported type": the
    # choices, the pulse test's kind: trapezoid among them, are Integers so that it can.)
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import ParameterSet, read_ssd

    path, _ = packages["step_response"]
    info = json.loads(zipfile.ZipFile(path).read("export.json"))
    with pytest.raises(Exception, match="fmi2DoStep failed with status 2"):
        simulate_ssp(str(path), stop_time=10 * info["step"], step_size=info["step"],
                     parameter_set=_fmpy_parameter_set(read_ssd(str(path)), ParameterSet))


OMSIMULATOR_RUNS = "OMSimulator PACKAGE.ssp --stopTime=STOP --resultFile=out.csv"
"""How an exported SSP runs in OMSimulator 3.0 to the scenario's stop time (the README's): its
command line sets every SSP's stop time (1 s unless --stopTime), not the SSP's own default
experiment, so the exported stop (the end of the last whole step) is passed. Its temporary
folder, in the working directory, it removes."""


OMSIMULATOR = FOREIGN_HOSTS / "omsimulator" / "OMSimulator"


@needs(OMSIMULATOR)
@pytest.mark.parametrize("stop", ["exported", "its own"])
@pytest.mark.parametrize("name", ["step_response", "pulse_test"])
def test_omsimulator_runs_the_ssp_as_orchestrate_run(packages, name, stop, tmp_path):
    # OMSimulator 3.0 (../shared/hosts), nothing in the environment: its fixed-step master from
    # the SSD's oms annotation, the parameters from the inline bindings (the choices as Integers),
    # the connections unit-checked (a generic signal's connector without a unit). With its own
    # stop, 1 s, its last step is shorter than the lines' (9.14e-6 s of 5.70e-5 s): taken as the
    # last, the lines' outputs interpolated there (a warning), no error.
    path, result = packages[name]
    info = json.loads(zipfile.ZipFile(path).read("export.json"))
    command = OMSIMULATOR_RUNS.replace("PACKAGE.ssp", str(path)).replace("STOP", repr(info["exported_stop_time"]))
    arguments = [a for a in command.split()[1:] if stop == "exported" or not a.startswith("--stopTime")]
    done = subprocess.run([str(OMSIMULATOR), *arguments], env=EMPTY, cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    text = done.stdout + done.stderr
    assert done.returncode == 0, text[-3000:]
    assert not [line for line in text.splitlines() if line.startswith("error:")], text[-3000:]
    with open(tmp_path / "out.csv") as f:
        header = [h.strip().strip('"') for h in f.readline().split(",")]
    rows = np.genfromtxt(tmp_path / "out.csv", delimiter=",", skip_header=1, ndmin=2)
    # OMSimulator writes a row before and after each step's exchange, with the same time: the last one
    time, last = np.unique(rows[::-1, 0], return_index=True)
    velocity = rows[::-1][last, header.index(f"{name}.{name}.cylinder.v")]
    assert np.all(np.isfinite(rows)) and time[-1] == pytest.approx(1.0 if stop == "its own" else info["exported_stop_time"])
    k = min(len(time), len(result.time))
    k -= not np.isclose(time[k - 1], result.time[k - 1], rtol=1e-11, atol=1e-15)  # its interpolated 1 s
    assert k >= len(result.time) - 1 and np.allclose(time[:k], result.time[:k], rtol=1e-11, atol=1e-15)
    peak = np.max(np.abs(result["cylinder.v"]))
    worst = np.max(np.abs(velocity[:k] - result["cylinder.v"][:k])) / peak
    print(f"{name}, {stop} stop: OMSimulator's cylinder.v within {worst:.2e} of the peak of orchestrate run's")
    assert worst <= 1e-9  # its CSV has 12 significant digits
