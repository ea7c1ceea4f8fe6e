"""SIGINT, SIGTERM, SIGHUP and SIGQUIT end a command with exit 130 / 143 / 129 / 131 and say what it
left, never blaming an FMU; a run killed at any moment (SIGKILL too) leaves the earlier result or a complete new one,
and the next run removes what the killed one left, in the result's folder and in /tmp.

``SERVO_INTERRUPT_TRIES`` (default 2) sets the number of random moments per signal; the closing
note of issue 11 reports a run with 20.
"""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, SCENARIOS

# The runs and sweeps killed here leave their semaphores to the resource tracker for a moment: the
# tests that watch /dev/shm (test_sweep_options) run on the same xdist worker, not beside them.
pytestmark = pytest.mark.xdist_group("signals")
TRIES = int(os.environ.get("SERVO_INTERRUPT_TRIES", "2"))
PULSE = SCENARIOS / "pulse_test.yaml"


def start(*args, tmp):
    env = {**os.environ, "TMPDIR": str(tmp)}
    return subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *map(str, args)], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def orchestrate(*args, tmp):
    process = start(*args, tmp=tmp)
    out, err = process.communicate(timeout=600)
    return process.returncode, out, err


def wait_for_simulation(process, parent, name, streamed=True, timeout=180):
    """Until the command has claimed its folder (its hidden folder is there) and, with
    ``streamed``, is simulating (rows have reached the results.csv it streams there)."""
    deadline = time.time() + timeout
    while time.time() < deadline and process.poll() is None:
        for folder in parent.glob(f".{name}.incomplete-*"):
            csv = folder / "results.csv"
            if not streamed or (csv.exists() and csv.stat().st_size > 10_000):
                return
        time.sleep(0.05)
    raise AssertionError("the command never started simulating")


def complete(folder) -> bool:
    """A whole result: run.json says how many rows results.csv has, and it has them."""
    run = json.loads((folder / "run.json").read_text())
    data = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1)
    return len(data) == run["rows"] and (folder / "plot.png").stat().st_size > 0


@pytest.fixture
def scratch(tmp_path):
    """An empty temporary directory for the commands (TMPDIR), checked empty afterwards."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    return tmp


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129),
                                          (signal.SIGQUIT, 131)])
def test_a_signal_ends_a_run_cleanly_and_keeps_the_earlier_result(signum, code, tmp_path, scratch, fmu_dir):
    out = tmp_path / "out"
    assert orchestrate("run", SCENARIOS / "step_response.yaml", "--set", "stop_time=20 ms", "--out", out,
                       tmp=scratch)[0] == 0
    before = (out / "results.csv").read_bytes()
    process = start("run", PULSE, "--set", "stop_time=3 s", "--out", out, tmp=scratch)
    wait_for_simulation(process, tmp_path, "out")
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    assert process.returncode == code, err
    name = signal.Signals(signum).name
    assert f"interrupted ({name}) at t = " in err and f"; no results written; {out} is unchanged" in err, err
    assert "Traceback" not in err and "FMU" not in err and "Fatal" not in err, err
    assert (out / "results.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "tmp"]
    assert list(scratch.iterdir()) == []  # its unzipped FMUs went with it


def test_a_killed_run_leaves_what_the_next_run_removes(tmp_path, scratch, fmu_dir):
    out = tmp_path / "out"
    process = start("run", PULSE, "--set", "stop_time=3 s", "--out", out, tmp=scratch)
    wait_for_simulation(process, tmp_path, "out")
    process.kill()
    process.communicate(timeout=60)
    assert list(tmp_path.glob(".out.incomplete-*")) and list(scratch.glob("servo-line-*-fmus-*"))
    assert not out.exists()
    assert orchestrate("run", SCENARIOS / "step_response.yaml", "--set", "stop_time=5 ms", "--out", out,
                       tmp=scratch)[0] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "tmp"] and complete(out)
    assert list(scratch.iterdir()) == []


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_a_run_interrupted_at_random_moments_leaves_the_earlier_result_or_a_new_one(signum, tmp_path, scratch,
                                                                                     fmu_dir):
    out = tmp_path / "out"
    assert orchestrate("run", SCENARIOS / "step_response.yaml", "--set", "stop_time=10 ms", "--out", out,
                       tmp=scratch)[0] == 0
    rng = random.Random(signum)
    outcomes = []
    for _ in range(TRIES):
        before = (out / "run.json").read_bytes()
        process = start("run", SCENARIOS / "step_response.yaml", "--set", f"stop_time={rng.uniform(5, 60):.1f} ms",
                        "--out", out, tmp=scratch)
        time.sleep(rng.uniform(0.2, 4.0))  # anywhere from start-up to the renames at the end
        process.send_signal(signum)
        _, err = process.communicate(timeout=120)
        assert "Traceback" not in err, err
        assert complete(out)  # the earlier result or the new one, whole
        outcomes.append("new" if (out / "run.json").read_bytes() != before else "earlier")
    assert orchestrate("run", SCENARIOS / "step_response.yaml", "--set", "stop_time=5 ms", "--out", out,
                       tmp=scratch)[0] == 0
    print(f"\n  {signal.Signals(signum).name}: {outcomes.count('earlier')} times the earlier result kept, "
          f"{outcomes.count('new')} times a complete new one")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "tmp"] and list(scratch.iterdir()) == []


def test_an_interrupted_sweep_writes_nothing_and_keeps_the_earlier_sweep(tmp_path, scratch, fmu_dir):
    out = tmp_path / "sweep"
    args = ("sweep", SCENARIOS / "step_response.yaml", "--workers", "1", "--out", out)
    assert orchestrate(*args, "--grid", "signal.amplitude=4 mA,5 mA", "--set", "stop_time=3 ms", tmp=scratch)[0] == 0
    before = sorted(p.name for p in out.rglob("*"))
    table = (out / "sweep.csv").read_bytes()
    process = start(*args, "--grid", "signal.amplitude=1 mA,2 mA,3 mA,6 mA,7 mA,8 mA", "--set", "stop_time=1 s",
                    tmp=scratch)
    wait_for_simulation(process, tmp_path, "sweep", streamed=False)
    time.sleep(8)  # the cluster is up, points are running
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert re.search(rf"interrupted \(SIGINT\)( with \d of 6 points done)?; no results written; {re.escape(str(out))} "
                     rf"is unchanged", err), err
    assert "Traceback" not in err
    assert sorted(p.name for p in out.rglob("*")) == before and (out / "sweep.csv").read_bytes() == table
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep", "tmp"]
    deadline = time.time() + 30  # the workers' own folders go when they have exited
    while list(scratch.iterdir()) and time.time() < deadline:
        time.sleep(0.5)
    assert list(scratch.iterdir()) == []


SWEEP_TRIES = int(os.environ.get("SERVO_INTERRUPT_SWEEP_TRIES", "1"))


def complete_sweep(folder) -> bool:
    """A whole sweep: sweep.json lists its points, each point folder is whole."""
    data = json.loads((folder / "sweep.json").read_text())
    points = sorted(p.name for p in folder.glob("point-*"))
    return points == [f"point-{k:03d}" for k in range(len(data["points"]))] and all(
        complete(folder / p) for p in points)


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM][:3 if SWEEP_TRIES > 1 else 1])
def test_a_sweep_interrupted_at_random_moments_leaves_the_earlier_sweep_or_a_new_one(signum, tmp_path, scratch,
                                                                                       fmu_dir):
    out = tmp_path / "sweep"
    args = ("sweep", SCENARIOS / "step_response.yaml", "--workers", "1", "--out", out)
    assert orchestrate(*args, "--grid", "signal.amplitude=4 mA,5 mA,6 mA", "--set", "stop_time=3 ms",
                       tmp=scratch)[0] == 0
    rng = random.Random(100 + signum)
    outcomes = []
    for _ in range(SWEEP_TRIES):
        before = (out / "sweep.json").read_bytes()
        n = rng.choice([2, 3, 4])
        process = start(*args, "--grid", "signal.amplitude=" + ",".join(f"{k + 1} mA" for k in range(n)), "--set",
                        f"stop_time={rng.uniform(2, 20):.1f} ms", tmp=scratch)
        time.sleep(rng.uniform(0.5, 12.0))
        process.send_signal(signum)
        _, err = process.communicate(timeout=180)
        assert "Traceback" not in err, err
        assert complete_sweep(out)
        outcomes.append("new" if (out / "sweep.json").read_bytes() != before else "earlier")
    assert orchestrate(*args, "--grid", "signal.amplitude=4 mA", "--set", "stop_time=2 ms", tmp=scratch)[0] == 0
    print(f"\n  sweep, {signal.Signals(signum).name}: {outcomes.count('earlier')} times the earlier sweep kept, "
          f"{outcomes.count('new')} times a complete new one")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep", "tmp"] and complete_sweep(out)
    deadline = time.time() + 30
    while list(scratch.iterdir()) and time.time() < deadline:
        time.sleep(0.5)
    assert list(scratch.iterdir()) == []
