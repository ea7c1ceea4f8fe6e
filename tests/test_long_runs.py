"""Long runs: results stream to disk (memory bounded whatever the stop time), output_interval
records every n-th point, max_steps refuses a run longer than asked for before it starts, and a
terminal shows progress with the real-time factor and the time left."""

from __future__ import annotations

import io
import json
import os
import pty
import select
import sys
import time
import tracemalloc

import numpy as np
import pytest

from conftest import ROOT, SCENARIOS
from orchestrator import cli
from orchestrator.core import runner
from orchestrator.core.errors import ScenarioError
from orchestrator.core.progress import Progress
from orchestrator.core.recording import CsvRecorder, MemoryRecorder, envelope
from orchestrator.core.results import write_run

VOLUME_ALONE = """\
description: a volume between a flow source and a pressure source (cheap, for long runs)
stop_time: {stop}
step: 10 us
components:
  source: {{type: FlowSource, parameters: {{flow: 1e-6}}}}
  volume: {{type: Volume}}
  end: {{type: PressureSource, parameters: {{pressure: 1 MPa}}}}
connections:
  - [source.port, volume.a]
  - [volume.b, end.port]
record: [source.port.p, source.port.q, end.port.q]
"""


def test_a_streamed_record_keeps_memory_bounded_whatever_the_length(write_scenario, tmp_path, fmu_dir, monkeypatch):
    """A run four times as long takes hardly more memory when streamed to results.csv (tracemalloc's
    peak, in-process), while its record in memory would be four times larger. (The plot's copy and
    the chunk are made small here, so that short runs show it.)"""
    from orchestrator.core import recording

    monkeypatch.setattr(recording, "PLOT_ROWS", 1000)
    monkeypatch.setattr(recording, "CHUNK_ROWS", 256)
    peaks, records = {}, {}
    for stop in ("0.01 s", "0.05 s", "0.2 s"):  # the first warms up (caches, imports)
        system = runner.load(write_scenario(VOLUME_ALONE.format(stop=stop)), say=lambda m: None)
        tracemalloc.start()
        try:
            prepared, result = runner.simulate(system, "in-process", recorder=CsvRecorder(tmp_path / "results.csv"))
            peaks[stop] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        records[stop] = result.rows * len(result.columns) * 8
        with open(tmp_path / "results.csv") as f:
            assert sum(1 for _ in f) == result.rows + 1 == result.n_steps + 2  # the header and every row
        assert len(result.data) <= 1000 + 2  # the plot's copy: the envelope
    print(f"\n  peak traced memory streamed: {peaks['0.05 s'] / 1e3:.0f} kB (5 000 steps), "
          f"{peaks['0.2 s'] / 1e3:.0f} kB (20 000 steps); the record in memory: {records['0.05 s'] / 1e3:.0f} kB, "
          f"{records['0.2 s'] / 1e3:.0f} kB")
    assert peaks["0.2 s"] - peaks["0.05 s"] < 0.25 * (records["0.2 s"] - records["0.05 s"])
    assert peaks["0.2 s"] < 0.5 * records["0.2 s"]


def test_the_streamed_results_csv_is_byte_for_byte_the_in_memory_one(tmp_path, fmu_dir):
    assert cli.main(["run", str(SCENARIOS / "step_response.yaml"), "--out", str(tmp_path / "cli")]) == 0
    prepared, result = runner.simulate(runner.load(SCENARIOS / "step_response.yaml", say=lambda m: None))
    write_run(tmp_path / "memory", prepared, result, "fmu")
    assert (tmp_path / "cli" / "results.csv").read_bytes() == (tmp_path / "memory" / "results.csv").read_bytes()


def test_output_interval_records_every_nth_point_of_the_same_run(tmp_path, fmu_dir, capsys):
    assert cli.main(["run", str(SCENARIOS / "step_response.yaml"), "--out", str(tmp_path / "every")]) == 0
    assert cli.main(["run", str(SCENARIOS / "step_response.yaml"), "--set", "output_interval=1 ms",
                     "--out", str(tmp_path / "some")]) == 0
    err = capsys.readouterr().err
    every = np.loadtxt(tmp_path / "every" / "results.csv", delimiter=",", skiprows=1)
    some = np.loadtxt(tmp_path / "some" / "results.csv", delimiter=",", skiprows=1)
    run = json.loads((tmp_path / "some" / "run.json").read_text())
    k = run["output_every_steps"]
    assert k == 18 and run["output_interval"] == pytest.approx(18 * 0.254 / (4 * 1113.8636845), rel=1e-6)
    assert len(some) == len(every[::k]) + 1 == run["rows"]  # every 18th and the last
    assert np.array_equal(some[:-1], every[::k]) and np.array_equal(some[-1], every[-1])  # the same physics
    assert "output_interval = 0.001 s is not a whole number of steps" in err  # 18 steps are 1.026 ms


def test_a_run_longer_than_max_steps_is_refused_before_it_starts_unless_asked_for(fmu_dir, tmp_path):
    path = SCENARIOS / "step_response.yaml"
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"--set stop_time=3600 s: stop_time = 3600 s at the step of "
                                            r"5\.70088e-05 s is 63 148 178 steps, more than max_steps = 5000000 "
                                            r".*--set max_steps=63211326"):
        runner.simulate(runner.load(path, ["stop_time=3600 s"], say=lambda m: None))
    assert time.perf_counter() - started < 2
    with pytest.raises(ScenarioError, match=r"more than max_steps = 1000"):
        runner.simulate(runner.load(path, ["max_steps=1000"], say=lambda m: None))
    prepared, result = runner.simulate(runner.load(path, ["max_steps=5300"], say=lambda m: None))
    assert result.n_steps == 5263


def test_the_envelope_keeps_each_buckets_extremes_in_order():
    t = np.arange(10.0)
    y = np.array([0, 5, -3, 1, 2, 2, 9, -9, 0, 1.0])
    out = envelope(np.column_stack([t, y]), 4)
    assert out[:, 0].tolist() == [0, 3, 4, 7, 8, 9]  # each bucket's first and last time
    assert out[:, 1].tolist() == [5, -3, 9, -9, 0, 1]  # its maximum and minimum, as they came


def test_progress_shows_simulated_time_real_time_factor_and_time_left():
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    progress = Progress(stream=screen, delay=0.0, refresh=0.0)
    for k in range(5):
        progress(k * 900.0, 3600.0)
        time.sleep(0.05)
    text = screen.getvalue()
    assert "t = 2700/3600 s" in text and "x real time" in text and " left" in text and "100%" in text
    quiet = io.StringIO()  # not a terminal: nothing
    Progress(stream=quiet, delay=0.0)(1.0, 2.0)
    assert quiet.getvalue() == ""


def test_a_long_run_on_a_terminal_shows_progress(tmp_path, fmu_dir):
    """The real command in a pseudo-terminal: a bar appears once the run takes a few seconds (with the
    compiled loop 10 min of pulse test, 10.5 million steps, every 10 ms recorded: about 6 s; on the
    pure path 8 s of it)."""
    from orchestrator.core import stepping

    span = ["stop_time=600 s", "output_interval=10 ms", "max_steps=11000000"] if stepping.COMPILED else ["stop_time=8 s"]
    pid, fd = pty.fork()
    if pid == 0:  # the child: the command on the terminal
        os.chdir(ROOT)
        os.execv(sys.executable, [sys.executable, "-m", "orchestrator.cli", "run", str(SCENARIOS / "pulse_test.yaml"),
                                  *(a for s in span for a in ("--set", s)), "--backend", "in-process",
                                  "--out", str(tmp_path / "out")])
    seen, deadline = b"", time.time() + 300
    while time.time() < deadline:
        ready, _, _ = select.select([fd], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
    _, status = os.waitpid(pid, 0)
    text = seen.decode("utf-8", "replace")
    assert os.waitstatus_to_exitcode(status) == 0, text
    assert "simulating" in text and "x real time" in text and "left" in text, text
    assert "t = 3.00" in text or "t = 3/3 s" in text or "100%" in text, text


def test_a_memory_record_too_large_for_an_analysis_is_refused(fmu_dir, monkeypatch):
    from orchestrator.core import recording

    monkeypatch.setattr(recording, "MEMORY_LIMIT", 1000)
    with pytest.raises(ScenarioError, match=r"stop_time: the record of 5264 rows of 8 values needs .* GiB in "
                                            r"memory .*record fewer rows with output_interval"):
        runner.simulate(runner.load(SCENARIOS / "step_response.yaml", say=lambda m: None), recorder=MemoryRecorder())


def test_the_3600_second_run_of_the_issue_is_accepted_with_max_steps(fmu_dir):
    """What the closing note measures by hand (1 h of simulated time, 63 million steps): here only
    that it sets up, with output_interval, within max_steps and the memory for its rows."""
    system = runner.load(SCENARIOS / "step_response.yaml", ["stop_time=3600 s", "output_interval=1 ms",
                                                            "max_steps=63300000"], say=lambda m: None)
    from orchestrator.core.master import prepare

    prepared = prepare(system, runner.backend("in-process"))
    try:
        assert prepared.n_steps == 63_148_178 and prepared.output_every == 18
        assert prepared.rows == 63_148_178 // 18 + 2
    finally:
        prepared.close()
