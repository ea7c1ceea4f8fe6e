"""``orchestrate sweep`` (and ``tune``'s Dask options) refuse bad options with exit 2 and a message
naming the option, the value and what is valid: a scheduler's address of the wrong form, one where
nothing listens or where a server that is not Dask answers (real sockets on 127.0.0.1), too many
or too few workers, two axes on one parameter, empty values, too many points or too much work. A
signal while the local cluster starts ends the command at once and leaves no process and no
/dev/shm entry. ``sweep.csv`` has its grid columns in SI with the unit in the header."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import tracemalloc
from http.server import BaseHTTPRequestHandler, HTTPServer

import pytest

from conftest import ROOT, SCENARIOS, seed_system
from orchestrator import cli
from orchestrator.core import parallel

SECONDS = 2.0
STEP = SCENARIOS / "step_response.yaml"
GRID = ("--grid", "signal.amplitude=4 mA,5 mA")


@pytest.fixture(scope="module")
def warm(fmu_dir):
    """One command run first, so that the imports and the FMU catalog are not any case's time."""
    cli.main(["validate", str(STEP)])


def refused(capsys, *argv, seconds=SECONDS):
    """Run ``orchestrate ARGV`` in this process: it must exit 2 within ``seconds``; its stderr."""
    capsys.readouterr()
    started = time.perf_counter()
    code = cli.main([str(a) for a in argv])
    took = time.perf_counter() - started
    err = capsys.readouterr().err
    assert code == 2, err
    assert took < seconds, f"{took:.2f} s: {err}"
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("address", ["bogus", "tcp://127.0.0.1", "http://127.0.0.1:8786", "tcp://127.0.0.1:99999",
                                     "tcp://:8786", "tcp://host name:8786", ""])
def test_a_scheduler_address_of_the_wrong_form_names_the_valid_forms(address, capsys, warm, tmp_path):
    for command in (["sweep", STEP, *GRID, "--out", tmp_path / "s"], ["tune", STEP, "--method", "ziegler-nichols"]):
        err = refused(capsys, *command, "--scheduler", address)
        assert f"--scheduler {address}".strip() + ":" in err and "tcp://HOST:PORT" in err, err
    assert not (tmp_path / "s").exists()


def test_a_port_where_nothing_listens_is_connection_refused_at_once(capsys, warm, tmp_path):
    with socket.socket() as s:  # a port that was free a moment ago, and nothing listens on it
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    err = refused(capsys, "sweep", STEP, *GRID, "--scheduler", f"tcp://127.0.0.1:{port}", "--out", tmp_path / "s")
    assert f"--scheduler tcp://127.0.0.1:{port}: connection refused" in err, err
    assert not (tmp_path / "s").exists()


@pytest.fixture
def servers():
    """Servers on 127.0.0.1 that are not Dask schedulers: ``text`` greets with a line of text,
    ``huge`` with what Dask would read as a frame of 3 EiB, ``http`` waits for a request."""
    greetings = {"text": b"220 mail.example.org ESMTP ready\r\n", "huge": (3 << 60).to_bytes(8, "little")}
    listeners = []
    ports = {}
    for name, greeting in greetings.items():
        listener = socket.create_server(("127.0.0.1", 0))
        listeners.append(listener)
        ports[name] = listener.getsockname()[1]

        def serve(listener=listener, greeting=greeting):
            with contextlib.suppress(OSError):  # closed at the end
                while True:
                    conn, _ = listener.accept()
                    conn.sendall(greeting)
                    threading.Timer(10, conn.close).start()

        threading.Thread(target=serve, daemon=True).start()
    http = HTTPServer(("127.0.0.1", 0), BaseHTTPRequestHandler)
    threading.Thread(target=http.serve_forever, daemon=True).start()
    ports["http"] = http.server_address[1]
    yield ports
    http.shutdown()
    for listener in listeners:
        listener.close()


@pytest.mark.parametrize("server", ["text", "huge", "http"])
def test_a_server_that_is_not_a_dask_scheduler_is_refused_quickly_in_bounded_memory(server, servers, capsys, warm,
                                                                                    tmp_path, monkeypatch):
    monkeypatch.setattr(parallel, "SCHEDULER_TIMEOUT", 0.5)  # the HTTP server says nothing until asked
    address = f"tcp://127.0.0.1:{servers[server]}"
    tracemalloc.start()
    try:
        err = refused(capsys, "sweep", STEP, *GRID, "--scheduler", address, "--out", tmp_path / "s")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert f"--scheduler {address}: " in err and "not a Dask scheduler" in err, err
    assert ("sent nothing within 0.5 s" in err) == (server == "http"), err
    assert peak < 50e6, f"{peak / 1e6:.0f} MB"
    # the library's own entry point probes too: a sweep run from Python is as safe
    from orchestrator.core.errors import ScenarioError

    with pytest.raises(ScenarioError, match="not a Dask scheduler"):
        with parallel.dask_client(scheduler=address):
            pass


def test_a_real_dask_scheduler_passes_the_probe():
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, protocol="tcp", dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster:
        assert parallel.scheduler_problem(cluster.scheduler_address, 2.0) is None
        assert parallel.scheduler_problem(cluster.scheduler_address.replace("tcp://", ""), 2.0) is None


@pytest.mark.parametrize("workers, says", [("0", "must be at least 1"), ("-4", "must be at least 1"),
                                           ("100000", "this machine holds at most")])
def test_workers_beyond_what_the_machine_holds_or_below_one_are_refused(workers, says, capsys, warm, tmp_path):
    for command in (["sweep", STEP, *GRID, "--out", tmp_path / "s"], ["tune", STEP, "--method", "ziegler-nichols"]):
        err = refused(capsys, *command, "--workers", workers)
        assert f"--workers {workers}: {says}" in err, err
    limit, why = parallel.local_worker_limit()
    if workers == "100000":
        assert f"at most {limit} local worker" in err and f"use at most --workers {limit}" in err and why in err


def test_the_worker_limit_counts_cores_and_memory(monkeypatch):
    cores = len(os.sched_getaffinity(0))
    monkeypatch.setattr(parallel, "_available_memory", lambda: 1.0e9)  # 1 GB: two workers of 400 MB
    assert parallel.local_worker_limit() == (min(cores, 2), f"{cores} core{'s' if cores > 1 else ''}; 1.0 GB of "
                                                            f"memory available, about 400 MB a worker")
    monkeypatch.setattr(parallel, "_available_memory", lambda: 1.0e8)  # less than one worker: still one
    assert parallel.local_worker_limit()[0] == 1
    assert parallel.workers_problem(2) is not None and parallel.workers_problem(1) is None


@pytest.mark.parametrize("grid, says", [
    (["signal.amplitude=4 mA,5 mA", "signal.amplitude=6 mA,7 mA"],
     "--grid signal.amplitude=6 mA,7 mA: signal.amplitude is also swept by --grid signal.amplitude=4 mA,5 mA"),
    (["cylinder.mass,cylinder.mass=40 kg,50 kg"], "--grid cylinder.mass,cylinder.mass=40 kg,50 kg: names cylinder.mass "
                                                  "twice"),
])
def test_two_axes_on_one_parameter_are_refused_naming_both(grid, says, capsys, warm, tmp_path):
    err = refused(capsys, "sweep", STEP, *[a for g in grid for a in ("--grid", g)], "--out", tmp_path / "s")
    assert says in err, err
    err = refused(capsys, "sweep", STEP, "--grid", "signal.amplitude=4 mA", "--set", "signal.amplitude=3 mA")
    assert "signal.amplitude is also set by --set signal.amplitude=3 mA" in err, err


def test_a_sweep_file_with_a_parameter_on_two_axes_or_in_set_is_refused(capsys, warm, tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(f"scenario: {STEP}\nset: {{cylinder.mass: 40 kg}}\ngrid:\n  - signal.amplitude: [4 mA, 5 mA]\n"
                    "  - cylinder.mass,signal.amplitude: [3, 4]\n")
    err = refused(capsys, "sweep", path, "--out", tmp_path / "s")
    assert f"{path}:5 grid[1]: signal.amplitude is also swept by {path}:4 grid[0]" in err, err
    assert f"{path}:5 grid[1]: cylinder.mass is also set by {path}:2 set.cylinder.mass" in err, err


@pytest.mark.parametrize("values, empty", [("5 mA,,10 mA", "value 2 of 3 is empty"),
                                           ("5 mA,10 mA,", "value 3 of 3 is empty"),
                                           (",5 mA", "value 1 of 2 is empty"),
                                           ("5 mA,6 mA,5 mA", "value 3 repeats an earlier one")])
def test_an_empty_or_repeated_value_in_an_axis_is_refused_naming_the_axis(values, empty, capsys, warm, tmp_path):
    err = refused(capsys, "sweep", STEP, "--grid", f"signal.amplitude={values}", "--out", tmp_path / "s")
    assert f"--grid signal.amplitude={values}: {empty}" in err, err
    path = tmp_path / "sweep.yaml"
    path.write_text(f"scenario: {STEP}\ngrid:\n  - signal.amplitude: [4 mA, null, '']\n")
    err = refused(capsys, "sweep", path, "--out", tmp_path / "s")
    assert f"{path}:3 grid[0]: value 2, 3 of 3 is empty" in err, err


def test_an_enormous_grid_is_refused_before_any_system_is_built(capsys, warm, tmp_path, monkeypatch):
    from orchestrator.core import runner

    def never(*args, **kwargs):
        raise AssertionError("a system was built")

    monkeypatch.setattr(runner, "load", never)
    axes = [a for k in range(10) for a in ("--grid", f"cylinder.p{k}=" + ",".join(str(v) for v in range(10)))]
    err = refused(capsys, "sweep", STEP, *axes, "--out", tmp_path / "s")
    assert "= 10000000000 points, more than the 1000 a sweep may have" in err and "cylinder.p9 (10 values)" in err
    assert err.count("\n") == 2, err  # one line: the grid, its count and the limit


def test_a_sweep_beyond_the_total_steps_is_refused_before_any_point_runs(capsys, warm, tmp_path, monkeypatch):
    """30 points of 1000 s at the 57 us step: 5.3e8 steps, refused as a run beyond max_steps is,
    with the grid, the count and how to ask for it; a 30-point grid is refused in the time of one
    point's set-up, before the other 29 systems are built."""
    def never(*args, **kwargs):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(parallel, "dask_client", never)
    masses = ",".join(f"{m} kg" for m in range(10, 101, 10))
    grid = ("--grid", "signal.amplitude=1 mA,2 mA,3 mA", "--grid", f"cylinder.mass={masses}")
    long = ("--set", "stop_time=1000 s", "--set", "max_steps=1e9")
    err = refused(capsys, "sweep", STEP, *grid, *long, "--out", tmp_path / "s")
    assert "--grid signal.amplitude=1 mA,2 mA,3 mA --grid cylinder.mass=" in err, err
    assert "signal.amplitude (3 values) x cylinder.mass (10 values) = 30 points take about 5.26e+08" in err, err
    assert "more than --max-total-steps 1e+08" in err and "run it on purpose with --max-total-steps 5.27e+08" in err
    assert not (tmp_path / "s").exists()
    err = refused(capsys, "sweep", STEP, *GRID, "--max-total-steps", "0")
    assert "--max-total-steps 0.0: must be a number of steps, at least 1" in err


def test_sweep_csv_has_its_grid_in_si_with_the_unit_in_the_header(tmp_path, fmu_dir, write_scenario, capsys):
    """The grid written in grams, tonnes and kilograms, a point the FMU rejects, and a reference:
    every row's mass in kg under 'cylinder.mass [kg]'; every figure a finite number or empty;
    sweep.json strict JSON with the same SI values; every folder (the failed point has none) a name
    output.name_problem passes."""
    from orchestrator.core.output import name_problem

    write_scenario(seed_system(stop_time="2 ms"))
    path = write_scenario("scenario: scenario.yaml\nset: {signal.amplitude: 4 mA}\nreference: {cylinder.mass: 0.06 t}\n"
                          "grid:\n  - cylinder.mass: [45000 g, 0.09 t, -1 kg]\n", "sweep.yaml")
    out = tmp_path / "s"
    assert cli.main(["sweep", str(path), "--workers", "1", "--out", str(out)]) == 1  # the -1 kg point failed
    with open(out / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert "cylinder.mass" not in rows[0] and "signal.amplitude [A]" not in rows[0]
    assert [(r["point"], r["status"], float(r["cylinder.mass [kg]"])) for r in rows] == [
        ("0", "ok", 45.0), ("1", "ok", 90.0), ("2", "failed", -1.0), ("reference", "ok", 60.0)]
    for r in rows:
        for column, cell in r.items():
            if column not in ("point", "status", "error") and cell:
                assert float(cell) == float(cell) and abs(float(cell)) < float("inf"), (column, cell)
    assert rows[0]["steady_output"] and not rows[2]["steady_output"]

    def strict(constant):
        raise AssertionError(f"{constant} in sweep.json")

    data = json.loads((out / "sweep.json").read_text(), parse_constant=strict)
    assert [p["values"]["cylinder.mass"] for p in data["points"]] == [45.0, 90.0, -1.0]
    assert data["reference"]["values"] == {"signal.amplitude": 0.004, "cylinder.mass": 60.0}
    assert data["units"]["cylinder.mass"] == "kg" and data["units"]["signal.amplitude"] == "A"
    assert [p["out"] for p in data["points"]] == ["point-000", "point-001", "point-002"]
    folders = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert folders == ["point-000", "point-001", "reference"] and all(name_problem(n) is None for n in folders)
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def _shm_mapped() -> set[str]:
    """The /dev/shm entries some live process maps (a semaphore in use, not leaked)."""
    mapped = set()
    for maps in (p for p in os.listdir("/proc") if p.isdigit()):
        try:
            with open(f"/proc/{maps}/maps") as f:
                mapped.update(line.split()[-1].rsplit("/", 1)[-1] for line in f if "/dev/shm/" in line)
        except OSError:
            continue
    return mapped


@pytest.mark.xdist_group("signals")  # its /dev/shm check must not see test_interrupts' killed sweeps
@pytest.mark.parametrize("signum, delay", [(signal.SIGINT, 0.3), (signal.SIGTERM, 1.0)])
def test_a_signal_while_the_cluster_starts_ends_the_sweep_at_once_and_leaves_nothing(signum, delay, tmp_path, fmu_dir):
    """SIGINT to the whole process group (a Ctrl-C at the terminal), SIGTERM to the command alone,
    at a random moment of the workers' start-up: exit 130 / 143 within 10 s, no traceback, no
    process of the command left, no /dev/shm entry left that no live process uses."""
    import psutil

    shm_before = set(os.listdir("/dev/shm"))
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    workers = str(min(2, parallel.local_worker_limit()[0]))
    process = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "sweep", str(STEP), *GRID, "--set",
                                "stop_time=2 ms", "--workers", workers, "--out", str(tmp_path / "s")], cwd=ROOT,
                               env={**os.environ, "TMPDIR": str(scratch)}, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(process.stderr), daemon=True)
    reader.start()
    deadline, seen = time.time() + 120, set()
    while not (seen and any("local Dask worker" in line for line in lines)) and time.time() < deadline:
        time.sleep(0.02)  # the cluster starts: its first process (the resource tracker) is there
        seen.update(c.pid for c in psutil.Process(process.pid).children(recursive=True))
    assert process.poll() is None, "".join(lines)
    moment = time.time() + delay
    while time.time() < moment:
        seen.update(c.pid for c in psutil.Process(process.pid).children(recursive=True))
        time.sleep(0.02)
    signalled = time.perf_counter()
    if signum == signal.SIGINT:
        os.killpg(process.pid, signum)
    else:
        process.send_signal(signum)
    process.wait(timeout=30)
    took = time.perf_counter() - signalled
    reader.join(5)
    err = "".join(lines)
    assert process.returncode == 128 + signum, err
    assert took < 10, f"{took:.1f} s"
    print(f"\n  {signal.Signals(signum).name} {delay:.2f} s into the start-up ({len(seen)} processes): exit "
          f"{took:.2f} s after it")
    assert "Traceback" not in err and "interrupted (" in err and "no results written" in err, err
    assert len(seen) >= 2 or delay < 1.0, f"no worker process had started {delay} s after the first child"
    for _ in range(50):  # the resource tracker goes when the command's last handle on it does
        alive = [pid for pid in seen if psutil.pid_exists(pid) and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE]
        if not alive:
            break
        time.sleep(0.1)
    assert alive == []
    leaked = set(os.listdir("/dev/shm")) - shm_before - _shm_mapped()
    assert leaked == set()
    assert not (tmp_path / "s").exists() and list(scratch.iterdir()) == []
