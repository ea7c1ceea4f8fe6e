"""Every class of bad input gets exit 2 and a located message, in bounded time and memory.

The cases run in one subprocess, one after the other through ``cli.main``, which reports each
one's wall time and the process's peak RSS after it: every case must end within
:data:`SECONDS` and the peak must stay under :data:`PEAK_MB` (the imports, FMUs and all).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT, SCENARIOS

SECONDS = 2.0
PEAK_MB = 500
STEP = (SCENARIOS / "step_response.yaml").read_text()
LOL = '"lol"'
BOMB = "".join(f"{a}: &{a} [{', '.join([f'*{p}' if p else LOL] * 9)}]\n" for a, p in zip("abcdefgh", [None, *"abcdefg"]))
"""Eight levels of nine aliases each: 43 million values when expanded."""

DRIVER = r"""
import contextlib, io, json, resource, sys, time
from orchestrator import cli
cases = json.load(sys.stdin)
with contextlib.redirect_stdout(io.StringIO()):  # imports, pint, the FMU catalog: not any case's cost
    cli.main(["validate", cases[0]["warm"]])
for case in cases:
    err = io.StringIO()
    started = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = cli.main(case["argv"])
        except BaseException as e:
            rc, _ = -1, err.write(f"Traceback: {e!r}")
    print(json.dumps({"name": case["name"], "rc": rc, "seconds": time.perf_counter() - started, "err": err.getvalue(),
                      "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}), flush=True)
"""


def scenario(tmp_path, name, text=None, data=None):
    path = tmp_path / f"{name}.yaml"
    if data is not None:
        path.write_bytes(data)
    else:
        path.write_text(text)
    return str(path)


def fifo(tmp_path) -> str:
    """A named pipe nobody writes to: reading it would block for ever."""
    path = tmp_path / "fifo.yaml"
    os.mkfifo(path)
    return str(path)


def cases(tmp_path):
    """(name, argv, expected pattern) for each input class of issues 11 and 19."""
    s = lambda name, text=None, data=None: scenario(tmp_path, name, text, data)  # noqa: E731
    out = str(tmp_path / "out")
    run = lambda path, *more: ["run", path, *more, "--out", out]  # noqa: E731
    yield "not UTF-8", run(s("latin1", data=STEP.replace("description: Open", "description: R\xe9ponse").encode("latin-1"))), \
        r"latin1\.yaml:9: not UTF-8 text \(byte 0xe9 at offset \d+\); save the scenario as UTF-8"
    yield "UTF-16", ["validate", s("utf16", data=STEP.encode("utf-16"))], r"utf16\.yaml:1: the scenario is UTF-16 text"
    yield "not UTF-8, compare", ["compare", s("compare", data=b"cases: {a: {scenario: caf\xe9.yaml}}\n")], \
        r"compare\.yaml:1: not UTF-8 text"
    yield "not UTF-8, vss-check model", ["vss-check", str(SCENARIOS / "vss_position.yaml"), "--model",
                                         str(tmp_path / "model.json")], r"model\.json:1: not UTF-8 text"
    yield "unbalanced parenthesis in a file", ["validate", s("paren", STEP.replace("port_volume_A: 0.5 in^3", "port_volume_A: 0.5 (in^3"))], \
        r"paren\.yaml:24 components\.valve\.parameters\.port_volume_A: '0\.5 \(in\^3' is not a quantity: unbalanced"
    yield "unbalanced parenthesis in --set", ["validate", str(SCENARIOS / "step_response.yaml"), "--set",
                                              "valve.port_volume_A=0.5 (in^3"], \
        r"--set valve\.port_volume_A=0\.5 \(in\^3: '0\.5 \(in\^3' is not a quantity: unbalanced parentheses"
    yield "infinite stop time", run(s("inf", STEP.replace("stop_time: 0.3 s", "stop_time: inf s"))), \
        r"inf\.yaml:10 stop_time: 'inf s' is not a finite number"
    yield "infinite stop time, export-ssp", ["export-ssp", str(SCENARIOS / "step_response.yaml"), "--set",
                                             "stop_time=inf s", "-o", str(tmp_path / "x.ssp")], \
        r"--set stop_time=inf s: 'inf s' is not a finite number"
    yield "infinite stop time, line-study", ["line-study", "--stop-time", "inf s", "--out", out], \
        r"--stop-time inf s: 'inf s' is not a finite number"
    yield "a million seconds", run(s("long", STEP.replace("stop_time: 0.3 s", "stop_time: 1e6 s"))), \
        r"long\.yaml:10 stop_time: stop_time = 1e\+06 s at the step of 5\.70088e-05 s is 1\.754e\+10 steps, more " \
        r"than max_steps = 5000000 .*--set max_steps="
    yield "20 000 nested brackets", ["validate", s("nested", STEP.replace("record: [", "x: " + "[" * 20000 + "]" * 20000
                                                                            + "\nrecord: ["))], \
        r"nested\.yaml:\d+: (nested more than 64 levels deep|not valid YAML: exceeded maximum nesting depth)"
    yield "alias bomb in the description", ["validate", s("bomb1", BOMB + STEP.replace(
        "description: Open", "description2: *h\ndescription: Open"))], \
        r"bomb1\.yaml:\d+: more than 100000 values with its YAML aliases expanded"
    yield "alias bomb in a connection", ["validate", s("bomb2", BOMB + STEP.replace(
        "[signal.y, valve.i]", "*h"))], r"bomb2\.yaml:\d+: more than 100000 values"
    yield "alias bomb in a parameter", ["validate", s("bomb3", BOMB + STEP.replace("amplitude: 5 mA", "amplitude: *h"))], \
        r"bomb3\.yaml:\d+: more than 100000 values"
    yield "code in a unit", ["validate", s("code", STEP.replace("length: 10 in", "length: \"__import__('os') in\"", 1))], \
        r"code\.yaml:29 components\.line_a\.parameters\.length: .* is not a quantity: unexpected \"'\" at character 12"
    yield "10**400", ["validate", s("pow", STEP.replace("length: 10 in", "length: 10**400 in", 1))], \
        r"pow\.yaml:29 components\.line_a\.parameters\.length: '10\*\*400 in': the exponent 400 is larger than 12"
    yield "9**9**9", ["validate", s("pow3", STEP.replace("length: 10 in", "length: 9**9**9 in", 1))], \
        r"pow3\.yaml:29 .*'9\*\*9\*\*9 in' is not a quantity: '\*\*' must follow a unit, once"
    yield "1e300 in, in-process", run(s("huge", STEP.replace("length: 10 in", "length: 1e300 in", 1)), "--backend",
                                      "in-process"), \
        r"huge\.yaml:29 components\.line_a\.parameters\.length: '1e300 in' is 2\.54e\+298 in SI units, beyond the range"
    yield "10^8 sections", ["validate", str(SCENARIOS / "step_response.yaml"), "--set", "line_a.sections=100000000"], \
        r"--set line_a\.sections=100000000: line_a \(Line\) rejects sections = 100000000: must be <= 10000"
    yield "10 MB scenario", ["validate", s("big", STEP + "#" + "x" * 10_000_000 + "\n")], \
        r"big\.yaml: the scenario is 9\.5 MiB; a scenario is at most 1024 kiB of text"
    yield "10 MB description", ["validate", s("bigdesc", STEP.replace("description: Open", "description: "
                                                                        + "x" * 10_000_000))], \
        r"bigdesc\.yaml: the scenario is 9\.5 MiB"
    yield "100 kB description", ["validate", s("desc", STEP.replace("description: Open", "description: "
                                                                     + "x" * 100_000))], \
        r"desc\.yaml:9 description: is 100081 characters long; a description is at most 2000"
    yield "1e300 psi", ["validate", str(SCENARIOS / "step_response.yaml"), "--set", "valve.supply_pressure=1e300 psi"], \
        r"--set valve\.supply_pressure=1e300 psi: '1e300 psi' is 6\.89e\+303 in SI units, beyond the range"
    yield "1e300 mA", ["validate", s("amp", STEP.replace("amplitude: 5 mA", "amplitude: 1e300 mA"))], \
        r"amp\.yaml:18 components\.signal\.parameters\.amplitude: '1e300 mA' is 1e\+297 in SI units"
    yield "self-connection", ["validate", s("self", STEP.replace("[valve.A, line_a.a]", "[valve.A, valve.A]"))], \
        r"self\.yaml:48 connections\[1\]: 'valve\.A' is connected to itself"
    yield "--grid labelled --grid", ["sweep", str(SCENARIOS / "step_response.yaml"), "--grid", "line_a.lenth=1 in,2 in",
                                     "--out", out], r"--grid line_a\.lenth=1 in,2 in: Line has no parameter 'lenth'"
    yield "unwritable --out", ["run", str(SCENARIOS / "pulse_test.yaml"), "--out", "/proc/servo-line-x"], \
        r"--out /proc/servo-line-x: cannot write into /proc"
    yield "--out .", ["run", str(SCENARIOS / "step_response.yaml"), "--out", "."], \
        r"--out \.: is the folder you are in"
    yield "an empty value", ["validate", s("empty", STEP.replace("length: 10 in", "length: ''", 1))], \
        r"empty\.yaml:29 .*the value is empty"
    yield "control characters", ["validate", s("ctrl", data=STEP.replace("description: Open", "description: Op\x1ben").encode())], \
        r"ctrl\.yaml:9: not valid YAML: the character '\\x1b' is not allowed in YAML"
    # issue 19
    yield "a YAML tag its value does not fit", ["validate", s("tag", STEP.replace("length: 10 in", "length: !!float 10 in",
                                                                                1))], \
        r"tag\.yaml:29 components\.line_a\.parameters\.length: not valid YAML: '10 in' is not a value of the tag !!float"
    yield "!!int 4.5", ["validate", s("tag2", STEP.replace("sections: 4", "sections: !!int 4.5", 1))], \
        r"tag2\.yaml:\d+ components\.line_a\.parameters\.sections: not valid YAML: '4\.5' is not a value of the tag !!int"
    yield "record: []", run(s("norecord", re.sub(r"^record: .*$", "record: []", STEP, flags=re.M))), \
        r"norecord\.yaml:\d+ record: is empty, so nothing would be recorded"
    yield "a FIFO as the scenario", ["validate", fifo(tmp_path)], r"fifo\.yaml: is a FIFO \(named pipe\), not a file"
    yield "a device as the scenario", ["run", "/dev/zero", "--out", out], r"/dev/zero: is a character device, not a file"
    yield "an --out name too long", ["run", str(SCENARIOS / "step_response.yaml"), "--out", str(tmp_path / ("o" * 300))], \
        r"--out \S+: has a name of 300 bytes; the file system takes 255"
    yield "--fmu-dir a file", ["validate", str(SCENARIOS / "step_response.yaml"), "--fmu-dir",
                               str(SCENARIOS / "step_response.yaml")], r"--fmu-dir \S+: is not a folder"
    yield "--fmu-dir /proc", ["validate", str(SCENARIOS / "step_response.yaml"), "--fmu-dir", "/proc"], \
        r"--fmu-dir /proc: holds no FMUs"
    yield "--fmu-dir below a file", ["list", "--fmu-dir", str(SCENARIOS / "step_response.yaml" / "x")], \
        r"--fmu-dir \S+: cannot build the FMUs there: Not a directory"
    yield "initial pressure -1e15 Pa", ["validate", str(SCENARIOS / "step_response.yaml"), "--set",
                                        "line_a.initial_pressure=-1e15 Pa"], \
        r"--set line_a\.initial_pressure=-1e15 Pa: line_a \(Line\) rejects initial_pressure = -1e\+15 Pa: must be >= -101325"
    yield "a diameter whose fourth power underflows", ["validate", str(SCENARIOS / "step_response.yaml"), "--set",
                                                     "line_a.diameter=1e-100"], \
        r"--set line_a\.diameter=1e-100: line_a \(Line\) rejects diameter = 1e-100 m: the model's arithmetic fails"
    yield "the same in line-study", ["line-study", "--diameter", "1e-320 m", "--out", out], \
        r"--diameter 1e-320 m: the MOC's line: diameter = \S+ m: the model's arithmetic fails"
    yield "a step too short to count the steps", ["validate", str(SCENARIOS / "step_response.yaml"), "--set",
                                                 "stop_time=1e6 s", "--set", "line_b.length=1e-300"], \
        r"--set stop_time=1e6 s: stop_time = 1e\+06 s at the step of \S+ s is more steps than can be counted"
    yield "supply pressure 1e15 Pa", ["validate", str(SCENARIOS / "step_response.yaml"), "--set",
                                      "valve.supply_pressure=1e15"], \
        r"--set valve\.supply_pressure=1e15: valve \(Servovalve\) rejects supply_pressure = 1e\+15 Pa: must be <= 1e\+09"


def test_each_bad_input_is_located_in_bounded_time_and_memory(tmp_path, fmu_dir):
    (tmp_path / "model.json").write_bytes(b'{"continuous": "caf\xe9"}')
    listed = list(cases(tmp_path))
    payload = [{"name": n, "argv": argv, "warm": str(SCENARIOS / "step_response.yaml")} for n, argv, _ in listed]
    done = subprocess.run([sys.executable, "-c", DRIVER], input=json.dumps(payload), cwd=tmp_path,
                          capture_output=True, text=True, timeout=600,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin", "TMPDIR": os.environ.get("TMPDIR", "/tmp")})
    assert done.returncode == 0, done.stderr[-3000:]
    results = {r["name"]: r for r in map(json.loads, done.stdout.splitlines())}
    assert len(results) == len(listed)
    print()
    wrong = []
    for name, _, pattern in listed:
        r = results[name]
        print(f"  {name:36s} exit {r['rc']}  {r['seconds'] * 1e3:7.1f} ms  peak RSS {r['peak_mb']:.0f} MB")
        if not (r["rc"] == 2 and "Traceback" not in r["err"] and re.search(pattern, r["err"])
                and r["seconds"] < SECONDS):
            wrong.append((name, r["rc"], round(r["seconds"], 2), pattern, r["err"]))
    assert not wrong, "\n".join(map(str, wrong))
    assert max(r["peak_mb"] for r in results.values()) < PEAK_MB
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".out*"))


@pytest.mark.parametrize("edit, pattern", [
    (("[signal.y, valve.i]", "[signal.y, valve.A]"), r"^\S+:47 connections\[0\]: 'valve\.A' is a hydraulic port"),
    (("[signal.y, valve.i]", "[signal.x, valve.i]"), r"^\S+:47 connections\[0\]: 'signal\.x' is not a port or signal"),
])
def test_a_wrong_connection_is_reported_once_without_follow_on_errors(edit, pattern, write_scenario, fmu_dir):
    from orchestrator.core import runner
    from orchestrator.core.errors import ScenarioError

    with pytest.raises(ScenarioError) as info:
        runner.load(write_scenario(STEP.replace(*edit)), say=lambda m: None)
    found = [str(p) for p in info.value.problems]
    assert len(found) == 1 and re.search(pattern, found[0]), found  # no "'5 mA' ... dimensionless", no "unconnected"
