"""The ``orchestrate`` command, run for real in a subprocess."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, SCENARIOS
from fmus import SLAVES

ORCHESTRATE = [sys.executable, "-m", "orchestrator.cli"]


def orchestrate(*args, cwd=ROOT):
    return subprocess.run(ORCHESTRATE + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_run_writes_results_run_json_and_plot(fmu_dir, tmp_path):
    out = tmp_path / "step"
    done = orchestrate("run", SCENARIOS / "step_response.yaml", "--out", out, "--set", "signal.amplitude=10 mA")
    assert done.returncode == 0, done.stderr
    assert "steps of 57.01 us" in done.stdout and "line_a: 4 sections" in done.stdout
    header = (out / "results.csv").read_text().splitlines()[0]
    assert header == "time,valve.i,cylinder.v,cylinder.x,valve.A.p,cylinder.A.p,cylinder.B.p,valve.B.p"
    data = np.loadtxt(out / "results.csv", delimiter=",", skiprows=1)
    assert data[0, 0] == 0.0 and data[-1, 0] >= 0.3
    assert np.all(data[:, 1] == 0.010)  # the override, in SI
    run = json.loads((out / "run.json").read_text())
    assert run["steps"] == len(data) - 1
    assert run["step"] == pytest.approx(0.254 / (4 * 1113.8636845), rel=1e-6)
    assert run["lines"]["line_a"] == {"sections": 4, "sections_chosen_from_step": False,
                                      "wave_travel_time": pytest.approx(2.28035e-4, rel=1e-5),
                                      "wave_speed_deviation": 0.0}
    assert run["components"]["signal"]["parameters"]["amplitude"] == 0.010
    assert run["columns"]["cylinder.v"] == "m/s" and run["columns"]["valve.i"] == "A"
    assert {"python", "fmpy", "pythonfmu", "numpy"} <= set(run["versions"])
    assert run["wall_time_s"] > 0
    assert (out / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_builds_missing_fmus_and_says_so(tmp_path):
    fmus = tmp_path / "fmus"
    done = orchestrate("run", SCENARIOS / "step_response.yaml", "--out", tmp_path / "out", "--fmu-dir", fmus,
                       "--set", "signal.amplitude=1 mA")
    assert done.returncode == 0, done.stderr
    assert "missing or older than the sources: building them" in done.stderr
    assert len(list(fmus.glob("*.fmu"))) == len(SLAVES)


def test_validate_and_list(fmu_dir):
    done = orchestrate("validate", SCENARIOS / "pulse_test.yaml")
    assert done.returncode == 0, done.stderr
    assert "valid; 5 components, 5 connections, step 57.0088 us, 17542 steps" in done.stdout
    done = orchestrate("list")
    assert done.returncode == 0, done.stderr
    assert "Line: Hydraulic line" in done.stdout
    assert "ports:   a (C-type), b (C-type)" in done.stdout
    assert "ports:   A (Q-type), B (Q-type)" in done.stdout
    assert "length = 0.254 m: length L of the line" in done.stdout


def test_bad_scenario_exits_2_without_traceback(fmu_dir, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "step_response.yaml").read_text().replace("stop_time: 0.3 s", "stop_time: -0.3 s"))
    done = orchestrate("run", bad, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert f"{bad}:" in done.stderr and "stop_time = -0.3 s must be positive" in done.stderr
    assert not (tmp_path / "out").exists()


def test_the_installed_entry_point_runs():
    exe = shutil.which("orchestrate")
    if exe is None:
        pytest.skip("the package is not installed (pip install -e .)")
    done = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "run" in done.stdout and "validate" in done.stdout
