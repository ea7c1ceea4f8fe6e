"""A user's files are never touched: every command claims its --out folder before it runs
(a new or empty folder, or an earlier result of this tool), refuses a file, and puts its result
in place whole; leftovers of killed runs are recognised and removed."""

from __future__ import annotations

import json
import os
import time

import pytest

from conftest import SCENARIOS
from orchestrator import cli
from orchestrator.core import output
from orchestrator.core.ownership import write_marker

STEP = SCENARIOS / "step_response.yaml"
SHORT = ["--set", "stop_time=5 ms"]
COMMANDS = {
    "run": ["run", STEP, *SHORT],
    "identify": ["identify", STEP, *SHORT],
    "sweep": ["sweep", STEP, "--grid", "signal.amplitude=5 mA,6 mA", "--workers", "1", *SHORT],
    "tune": ["tune", SCENARIOS / "pid_velocity.yaml", "--method", "ziegler-nichols", *SHORT],
    "compare": ["compare", SCENARIOS / "compare_velocity.yaml"],
    "vss-check": ["vss-check", SCENARIOS / "vss_position.yaml", *SHORT],
    "line-study": ["line-study", "--stop-time", "5 ms"],
}


def main(*args) -> int:
    return cli.main([str(a) for a in args])


def listing(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_users_file_in_the_out_folder_survives_every_command(command, tmp_path, capsys, fmu_dir):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    started = time.perf_counter()
    assert main(*COMMANDS[command], "--out", out) == 2
    err = capsys.readouterr().err
    assert f"--out {out}: holds files this tool did not write (notes.txt)" in err, err
    assert time.perf_counter() - started < 5  # refused before anything ran
    assert listing(tmp_path) == ["out", "out/notes.txt"] and (out / "notes.txt").read_text() == "my notes"


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_out_naming_a_file_is_refused_by_every_command(command, tmp_path, capsys, fmu_dir):
    taken = tmp_path / "taken.csv"
    taken.write_text("a user's table")
    assert main(*COMMANDS[command], "--out", taken) == 2
    assert f"--out {taken}: exists and is not a folder" in capsys.readouterr().err
    assert taken.read_text() == "a user's table" and listing(tmp_path) == ["taken.csv"]


@pytest.mark.parametrize("command, suffix", [("export-ssp", ".ssp"), ("export-fmu", ".fmu")])
def test_exports_never_replace_a_file_they_did_not_write(command, suffix, tmp_path, capsys, fmu_dir):
    target = tmp_path / f"servo{suffix}"
    target.write_bytes(b"someone else's file")
    assert main(command, STEP, "-o", target) == 2
    assert "exists and was not written by this tool" in capsys.readouterr().err
    assert target.read_bytes() == b"someone else's file"
    target.unlink()
    assert main(command, STEP, "-o", target) == 0
    first = target.stat().st_mtime_ns
    assert main(command, STEP, "-o", target) == 0  # its own export: replaced
    assert target.stat().st_mtime_ns >= first and listing(tmp_path) == [target.name]


def test_a_result_replaces_only_an_earlier_result_of_this_tool(tmp_path, capsys, fmu_dir):
    out = tmp_path / "out"
    out.mkdir()  # an empty folder is taken
    assert main("run", STEP, *SHORT, "--out", out) == 0
    marker = json.loads((out / output.MARKER).read_text())
    assert marker["tool"] == output.TOOL and set(marker["files"]) == {"results.csv", "run.json", "plot.png"}
    first = (out / "run.json").read_text()
    assert main("run", STEP, "--set", "stop_time=6 ms", "--out", out) == 0  # its own earlier result: replaced
    assert (out / "run.json").read_text() != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing beside it
    (out / "notes.txt").write_text("added by the user")
    assert main("run", STEP, *SHORT, "--out", out) == 2
    assert "holds files this tool did not write (notes.txt)" in capsys.readouterr().err
    (out / "notes.txt").unlink()
    (out / "results.csv").write_text("edited by the user")  # a file of ours, changed: the user's now
    assert main("run", STEP, *SHORT, "--out", out) == 2
    assert "holds files changed since this tool wrote them (results.csv)" in capsys.readouterr().err
    assert (out / "results.csv").read_text() == "edited by the user"


def test_a_look_alike_of_an_earlier_result_is_not_a_result(tmp_path, capsys, fmu_dir):
    """Before the marker had checksums, a folder was taken for an earlier result by its run.json;
    now nothing but a trusted marker proves a result, and a look-alike is the user's."""
    out = tmp_path / "results" / "pulse_test"
    out.mkdir(parents=True)
    (out / "run.json").write_text(json.dumps({"scenario": "x.yaml", "steps": 10, "versions": {}}))
    (out / "results.csv").write_text("time\n0\n")
    (out / "plot.png").write_bytes(b"\x89PNG")
    assert main("run", STEP, *SHORT, "--out", out) == 2
    assert "holds files this tool did not write (plot.png, results.csv, run.json)" in capsys.readouterr().err
    assert json.loads((out / "run.json").read_text())["steps"] == 10


def test_out_of_a_parent_of_results_is_refused_and_loses_nothing(tmp_path, fmu_dir):
    results = tmp_path / "results"
    assert main("run", STEP, *SHORT, "--out", results / "a") == 0
    assert main("run", STEP, *SHORT, "--out", results) == 2  # "results" is not itself a result
    assert (results / "a" / "results.csv").is_file()


def test_the_folder_one_is_in_and_unwritable_places_are_refused_at_once(tmp_path, capsys, monkeypatch, fmu_dir):
    monkeypatch.chdir(tmp_path)
    assert main("run", STEP, *SHORT, "--out", ".") == 2
    assert "is the folder you are in" in capsys.readouterr().err
    started = time.perf_counter()
    assert main("run", SCENARIOS / "pulse_test.yaml", "--out", "/proc/servo-line-test") == 2  # a 1 s run: not started
    assert time.perf_counter() - started < 3
    assert "--out /proc/servo-line-test: cannot write into /proc" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_leftovers_of_killed_runs_are_removed_by_the_next_run_into_the_same_place(tmp_path, fmu_dir):
    out = tmp_path / "out"
    dead = 2**22 + 12345  # above any pid_max here: no such process
    assert not output.alive(dead)
    killed = tmp_path / f".out.incomplete-{dead}"
    killed.mkdir()
    write_marker(killed, "run", incomplete=True)  # what a claim writes
    (killed / "results.csv").write_text("looks complete")
    foreign = tmp_path / f".out.incomplete-{dead + 1}"  # the name, but not ours: left alone
    foreign.mkdir()
    copied = tmp_path / f".out.incomplete-{dead + 2}"  # the name and a copy of our marker: not proof
    copied.mkdir()
    (copied / output.MARKER).write_text((killed / output.MARKER).read_text())
    assert main("run", STEP, *SHORT, "--out", out) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([foreign.name, copied.name, "out"])


def test_an_earlier_result_set_aside_by_a_killed_run_is_put_back(tmp_path, fmu_dir):
    assert main("run", STEP, *SHORT, "--out", tmp_path / "out") == 0
    before = (tmp_path / "out" / "results.csv").read_bytes()
    (tmp_path / "out").rename(tmp_path / f".out.old-{2**22 + 7}")  # killed between the two renames
    claimed = output.claim(tmp_path / "out", "run")
    assert (tmp_path / "out" / "results.csv").read_bytes() == before
    claimed.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("exchange", [True, False])
def test_a_commit_replaces_the_earlier_result_whole(tmp_path, monkeypatch, exchange):
    """With the atomic exchange of Linux, and with the two renames where there is none."""
    if not exchange:
        monkeypatch.setattr(output, "_exchange", lambda a, b: False)
    for n in range(3):
        with output.claim(tmp_path / "out", "run") as folder:
            (folder.path / "results.csv").write_text(f"run {n}")
            if n == 1:
                (folder.path / "extra.txt").write_text("only in run 1")
    assert (tmp_path / "out" / "results.csv").read_text() == "run 2"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [output.MARKER, "results.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_claim_removes_the_parent_folders_it_made(tmp_path):
    claimed = output.claim(tmp_path / "a" / "b" / "out", "run")
    claimed.discard()
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_replaces_an_earlier_sweep_whole(tmp_path, fmu_dir):
    """A 3-point sweep, then a 2-point one into the same folder: no stale point stays."""
    out = tmp_path / "sweep"
    args = ["sweep", STEP, "--workers", "1", "--set", "stop_time=3 ms", "--out", out]
    assert main(*args[:2], "--grid", "signal.amplitude=4 mA,5 mA,6 mA", *args[2:]) == 0
    assert sorted(p.name for p in out.glob("point-*")) == ["point-000", "point-001", "point-002"]
    assert main(*args[:2], "--grid", "signal.amplitude=4 mA,5 mA", *args[2:]) == 0
    assert sorted(p.name for p in out.glob("point-*")) == ["point-000", "point-001"]  # no stale point-002
    assert len((out / "sweep.csv").read_text().splitlines()) == 3
