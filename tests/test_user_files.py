"""Nothing outside the result is ever written (issue 19): every data-loss case a fuzz pass found,
each checked by the checksums of the user's files and a listing of the folders around them,
before and after."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

import build_fmus
from conftest import ROOT, SCENARIOS
from orchestrator import cli
from orchestrator.core import output, ownership

STEP = SCENARIOS / "step_response.yaml"
SHORT = ["--set", "stop_time=3 ms"]
DEAD = 2**22 + 4242
"""Above any pid_max here: no such process."""


def main(*args) -> int:
    return cli.main([str(a) for a in args])


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` with a checksum of its content (folders as ``"dir"``)."""
    found = {}
    for path in sorted(Path(folder).rglob("*")):
        key = str(path.relative_to(folder))
        found[key] = "dir" if path.is_dir() and not path.is_symlink() else hashlib.sha256(path.read_bytes()).hexdigest()
    return found


def refused(capsys, *args, within: float = 2.0) -> str:
    """Run the command, check that it exits 2 within ``within`` seconds, return its stderr."""
    started = time.perf_counter()
    code = main(*args)
    took = time.perf_counter() - started
    err = capsys.readouterr().err
    assert code == 2, err
    assert took < within, f"took {took:.1f} s"
    assert "Traceback" not in err
    return err


def a_scenario(tmp_path: Path) -> Path:
    text = STEP.read_text()
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name, said", [
    ("..", "is '..'"), (".", "is '.'"), ("a/b", "holds a '/'"), ("../../evil", "holds a '/'"),
    ("tab\there", "control character"), (".hidden", "starts with a '.'"), ("x" * 201, "201 bytes long"),
])
def test_a_comparison_case_whose_name_escapes_its_folder_is_refused(name, said, tmp_path, capsys, fmu_dir):
    work = tmp_path / "work"
    work.mkdir()
    scenario = a_scenario(work)
    (work / "notes.txt").write_text("the user's")
    comparison = work / "c.yaml"
    comparison.write_text(f"variable: cylinder.v\nreference: 1 in/s\ncases:\n  {json.dumps(name)}: "
                          f"{{scenario: {scenario.name}}}\n  ok: {{scenario: {scenario.name}}}\n")
    before = snapshot(tmp_path)
    err = refused(capsys, "compare", comparison, "--out", work / "o")
    assert f"{comparison}:4 cases." in err and said in err and "names the case's folder" in err, err
    assert snapshot(tmp_path) == before


def test_case_labels_that_read_alike_get_folders_inside_the_result(tmp_path, capsys, fmu_dir):
    """Labels that pass the check but become dots after the folder-name mapping stay inside."""
    scenario = a_scenario(tmp_path)
    comparison = tmp_path / "c.yaml"
    comparison.write_text("variable: cylinder.v\nreference: 1 in/s\ncases:\n  ' .. ': {scenario: s.yaml, set: "
                          "{stop_time: 3 ms}}\n  '*..*': {scenario: s.yaml, set: {stop_time: 3 ms}}\n")
    assert scenario.exists()
    assert main("compare", comparison, "--out", tmp_path / "o") == 0, capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.yaml", "o", "s.yaml"]
    cases = sorted(p.name for p in (tmp_path / "o").iterdir() if p.is_dir())
    assert cases == ["case-..", "case-..-"]


def test_an_instance_name_too_long_for_a_file_name_is_refused(tmp_path, capsys, fmu_dir):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(STEP.read_text().replace("signal", "s" + "x" * 250))
    before = snapshot(tmp_path)
    err = refused(capsys, "validate", scenario)
    assert "the instance name is 251 bytes long" in err, err
    assert snapshot(tmp_path) == before


@pytest.fixture
def users_fmus(tmp_path, fmu_dir) -> Path:
    """A user's folder of FMUs: a copy of our Line.fmu and a README of theirs."""
    folder = tmp_path / "myfmus"
    folder.mkdir()
    shutil.copy2(fmu_dir / "Line.fmu", folder / "Line.fmu")
    (folder / "README.txt").write_text("my FMUs")
    return folder


@pytest.mark.parametrize("command", ["list", "validate", "run"])
def test_a_users_fmu_folder_is_used_as_it_is_and_never_built_into(command, users_fmus, tmp_path, capsys, monkeypatch):
    scenario = a_scenario(tmp_path)
    monkeypatch.setattr(build_fmus, "sources_hash", lambda: "changed sources: every folder of ours is stale")
    before = snapshot(tmp_path)
    args = {"list": ["list"], "validate": ["validate", scenario], "run": ["run", scenario, "--out", tmp_path / "o"]}
    code = main(*args[command], "--fmu-dir", users_fmus)
    err = capsys.readouterr()
    if command == "list":
        assert code == 0 and "Line:" in err.out and "Servovalve" not in err.out
    else:
        assert code == 2
        assert f"unknown component type 'Servovalve'; types in {users_fmus}: Line" in err.err, err.err
    assert "building" not in err.err
    assert snapshot(tmp_path) == before


def test_the_fmu_folder_variable_is_read_only_too(users_fmus, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SERVO_FMU_DIR", str(users_fmus))
    monkeypatch.setattr(build_fmus, "sources_hash", lambda: "changed")
    before = snapshot(tmp_path)
    assert main("list") == 0
    assert snapshot(tmp_path) == before
    (users_fmus / "Line.fmu").unlink()
    err = refused(capsys, "list")
    assert f"$SERVO_FMU_DIR {users_fmus}: holds no FMUs (*.fmu)" in err, err


@pytest.mark.parametrize("where, said", [
    ("/", "holds no FMUs"), ("/proc", "holds no FMUs"), ("EMPTY", "holds no FMUs"), ("FILE", "is not a folder"),
    ("/sys/servo-line-nothing", "cannot build the FMUs there: Operation not permitted"),
    ("/proc/servo-line-nothing", "cannot build the FMUs there: No such file or directory"),
    ("FILE/x", "cannot build the FMUs there: Not a directory"),
])
def test_an_fmu_folder_that_is_none_is_a_located_error(where, said, tmp_path, capsys, fmu_dir):
    """A folder that does not exist yet is built into (created); every other kind that is not a
    folder of FMUs is refused, and nothing is written."""
    (tmp_path / "FILE").write_text("a user's file")
    (tmp_path / "EMPTY").mkdir()
    folder = where.replace("FILE", str(tmp_path / "FILE")).replace("EMPTY", str(tmp_path / "EMPTY"))
    root_before = sorted(os.listdir("/"))
    before = snapshot(tmp_path)
    err = refused(capsys, "validate", STEP, "--fmu-dir", folder)
    assert f"--fmu-dir {folder}: {said}" in err, err
    assert snapshot(tmp_path) == before and sorted(os.listdir("/")) == root_before


def test_corrupt_and_truncated_fmus_are_named(users_fmus, tmp_path, capsys, fmu_dir):
    data = (fmu_dir / "Cylinder.fmu").read_bytes()
    (users_fmus / "Cylinder.fmu").write_bytes(data[: len(data) // 2])  # truncated: no central directory
    (users_fmus / "Volume.fmu").write_bytes(b"not a zip at all")
    with zipfile.ZipFile(users_fmus / "Empty.fmu", "w") as z:  # a zip without a model description
        z.writestr("readme.txt", "x")
    before = snapshot(tmp_path)
    err = refused(capsys, "validate", STEP, "--fmu-dir", users_fmus)
    for name in ("Cylinder.fmu", "Volume.fmu", "Empty.fmu"):
        assert f"--fmu-dir {users_fmus}: {name} cannot be read as an FMU" in err, err
    assert snapshot(tmp_path) == before


def test_build_fmus_refuses_a_folder_it_did_not_make(users_fmus, tmp_path):
    before = snapshot(tmp_path)
    for dest in (users_fmus, Path("/")):
        done = subprocess.run([sys.executable, str(ROOT / "build_fmus.py"), "--dest", str(dest)], cwd=tmp_path,
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and f"error: --dest {dest}: holds files a build of this tool did not make" in \
            done.stderr, done.stderr
    assert snapshot(tmp_path) == before


def test_a_folder_build_fmus_made_is_rebuilt_when_stale(tmp_path, capsys, monkeypatch, fmu_dir):
    """The one kind of --fmu-dir the orchestrator builds into besides build/fmus."""
    dest = tmp_path / "built"
    built = build_fmus.build_all(dest, say=lambda m: None)
    assert build_fmus.built_here(dest) and len(built) == len(list(dest.glob("*.fmu")))
    monkeypatch.setattr(build_fmus, "up_to_date", lambda d: False)
    rebuilt = []
    monkeypatch.setattr(build_fmus, "build_all", lambda d, say=print: rebuilt.append(Path(d)))
    assert main("list", "--fmu-dir", dest) == 0
    assert rebuilt == [dest]
    (dest / "mine.txt").write_text("the user's")  # now it holds something of the user's: read-only
    rebuilt.clear()
    assert main("list", "--fmu-dir", dest) == 0 and rebuilt == []
    copy = tmp_path / "copy"  # a copy of a build folder: its manifest names another folder
    shutil.copytree(dest, copy)
    (copy / "mine.txt").unlink()
    assert main("list", "--fmu-dir", copy) == 0 and rebuilt == []
    capsys.readouterr()


def test_an_earlier_result_edited_to_the_same_size_is_refused(tmp_path, capsys, fmu_dir):
    out = tmp_path / "out"
    assert main("run", STEP, *SHORT, "--out", out) == 0
    data = (out / "results.csv").read_bytes()
    at = data.index(b"e-", 200) - 1  # a digit of a number: the same size, another value
    digit = data[at:at + 1]
    (out / "results.csv").write_bytes(data[:at] + (b"1" if digit != b"1" else b"2") + data[at + 1:])
    assert (out / "results.csv").stat().st_size == len(data)
    before = snapshot(tmp_path)
    err = refused(capsys, "run", STEP, *SHORT, "--out", out)
    assert "holds files changed since this tool wrote them (results.csv)" in err and "move those files away" in err
    assert snapshot(tmp_path) == before


def test_a_marker_the_tool_did_not_write_proves_nothing(tmp_path, capsys, fmu_dir):
    """A user's file under the marker's name (in its format, even), and a copy of a real result."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.csv").write_text("1,2,3")
    (mine / output.MARKER).write_text(json.dumps({"tool": output.TOOL, "format": ownership.FORMAT,
                                                 "files": {"data.csv": {"size": 5}}}))
    real = tmp_path / "real"
    assert main("run", STEP, *SHORT, "--out", real) == 0
    copy = tmp_path / "copy"
    shutil.copytree(real, copy)
    before = snapshot(tmp_path)
    for folder in (mine, copy):
        err = refused(capsys, "run", STEP, *SHORT, "--out", folder)
        assert f"its {output.MARKER} does not prove it a result of this tool" in err, err
    assert snapshot(tmp_path) == before
    assert main("run", STEP, *SHORT, "--out", real) == 0  # the real one is still its own


def test_folders_named_like_leftovers_are_kept_unless_they_prove_themselves(tmp_path, capsys, fmu_dir):
    users = tmp_path / f".out.incomplete-{DEAD}"
    users.mkdir()
    (users / "results.csv").write_text("the user's")
    old = tmp_path / f".out.old-{DEAD}"  # named like an earlier result set aside, but the user's
    old.mkdir()
    (old / "notes.txt").write_text("the user's")
    (old / output.MARKER).write_text(json.dumps({"tool": output.TOOL, "format": ownership.FORMAT, "files": {},
                                                "folder": {"device": 0, "inode": 0}}))
    before = snapshot(tmp_path)
    assert main("run", STEP, *SHORT, "--out", tmp_path / "out") == 0
    after = snapshot(tmp_path)
    assert {k: v for k, v in after.items() if not k.startswith("out")} == before


def test_a_work_folder_of_this_process_that_is_not_ours_is_left_alone(tmp_path, capsys, fmu_dir):
    users = tmp_path / f".out.incomplete-{os.getpid()}"
    users.mkdir()
    (users / "keep.txt").write_text("the user's")
    before = snapshot(tmp_path)
    err = refused(capsys, "run", STEP, *SHORT, "--out", tmp_path / "out")
    assert "is not this tool's work folder; move it away" in err
    assert snapshot(tmp_path) == before


def test_temporary_folders_are_removed_only_with_their_marker(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    users = tmp_path / f"servo-line-{DEAD}-mine"
    users.mkdir()
    (users / "data").write_text("the user's")
    ours = ownership.temporary_folder("fmus")
    (ours / "x").write_text("unzipped")
    stale = ours.with_name(ours.name.replace(f"-{os.getpid()}-", f"-{DEAD}-"))
    ours.rename(stale)  # as if its process had been killed
    assert output.remove_stale_temporary() == []  # renamed: its marker's pid is not the name's
    data = json.loads((stale / ownership.TEMPORARY_MARKER).read_text())
    (stale / ownership.TEMPORARY_MARKER).write_text(json.dumps({**data, "pid": DEAD}))
    assert output.remove_stale_temporary() == [stale]
    assert sorted(p.name for p in tmp_path.iterdir()) == [users.name] and (users / "data").read_text() == "the user's"


def test_an_out_name_longer_than_the_file_system_takes_is_refused(tmp_path, capsys, fmu_dir):
    before = snapshot(tmp_path)
    for n in (240, 300):
        err = refused(capsys, "run", STEP, *SHORT, "--out", tmp_path / ("o" * n))
        assert f"has a name of {n} bytes; the file system takes 255" in err, err
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command, suffix", [("export-ssp", ".ssp"), ("export-fmu", ".fmu")])
def test_an_export_is_replaced_only_while_it_is_the_tools_own_and_unchanged(command, suffix, tmp_path, capsys,
                                                                             fmu_dir):
    """A look-alike (a user's archive with our marker's entry), a copy, and an export another
    tool opened and saved are the user's."""
    from orchestrator.exports.files import MARKER_NAME

    ours = tmp_path / f"ours{suffix}"
    assert main(command, STEP, "-o", ours) == 0
    with zipfile.ZipFile(ours) as z:
        marker = z.read(MARKER_NAME)
    look_alike = tmp_path / f"look-alike{suffix}"
    with zipfile.ZipFile(look_alike, "w") as z:
        z.writestr("data.txt", "the user's")
        z.writestr(MARKER_NAME, marker)
    copy = tmp_path / f"copy{suffix}"
    shutil.copy2(ours, copy)
    edited = tmp_path / f"edited{suffix}"
    shutil.copy2(ours, edited)
    with zipfile.ZipFile(edited, "a") as z:
        z.writestr("notes.txt", "added by another tool")
    before = snapshot(tmp_path)
    for path in (look_alike, copy, edited):
        err = refused(capsys, command, STEP, "-o", path, within=10)
        assert f"-o {path}: exists and was not written by this tool (or was changed since)" in err, err
    assert snapshot(tmp_path) == before
    assert main(command, STEP, "-o", ours) == 0  # its own, unchanged: replaced
