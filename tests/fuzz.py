"""Fuzzing ``orchestrate``: seeded cases of every strategy in tests/fuzz_cases.py, in this process.

    python tests/fuzz.py --cases 5000 --seed 1            # by hand; tests/test_fuzz.py runs a few hundred
    python tests/fuzz.py --cases 500 --strategies names,fmu_dir

Every case runs in one sandbox folder (its working folder), which holds the user's files: notes,
a folder of their own FMUs, a folder of corrupt FMUs, a copy of an earlier result, a look-alike
of one, a folder with a marker of their own, a folder named like the tool's leftovers. What must
hold for every case:

- exit 0 and, for a run, a ``results.csv`` whose every value is finite, and every JSON it wrote
  strict (no NaN); or exit 2 with every problem located (a file with its line, or the option it
  came from; argparse's own usage errors count); or exit 1 with the simulation error's instance
  and time (a value in range that makes a component fail when it steps), or a sweep whose failed
  points are listed;
- no traceback, no exception escaping ``cli.main``;
- nothing in the sandbox changed but what the case may write (its ``--out`` or ``-o`` when they
  name a new place), and that is either absent or wholly the tool's (its trusted marker);
  nothing of the tool's left in the temporary directory;
- at most :data:`CASE_SECONDS` of wall time and :data:`CASE_MB` of peak memory growth (a case that
  hangs is killed after :data:`HANG_SECONDS` and reported).

It prints one line per failing case and a JSON summary as its last line (cases, outcomes per
strategy, failures, the slowest case, the process's peak RSS).
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import hashlib
import io
import json
import os
import random
import re
import resource
import shutil
import socket
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import build_fmus  # noqa: E402
import fuzz_cases  # noqa: E402
from orchestrator import cli  # noqa: E402
from orchestrator.core.ownership import foreign_files, trusted_marker  # noqa: E402
from orchestrator.exports.files import written_here  # noqa: E402

CASE_SECONDS = 10.0
CASE_MB = 500
HANG_SECONDS = 120
LOCATED = re.compile(r"^  (?:\S+(?::\d+)?(?: \S.*?)?|--[\w-]+(?: .*?)?|-o .*?|\$\w+ .*?): \S.*")
SIMULATION = re.compile(r"^error: the simulation failed: \w+ at t = [-+0-9.e]+ s: .+")
ANALYSIS = re.compile(r"^error: (?!the scenario has)(?!the simulation failed)\w.{20,}")
"""An analysis that cannot be done on what the run gave (tune's reaction curve that does not move)."""
ARGPARSE = re.compile(r"^orchestrate( [\w-]+)?: error: (argument |the following arguments|unrecognized arguments|"
                      r"one of the arguments|invalid choice)")
SCRATCH = {"case.yaml", "c.yaml"}
"""Files each case writes into the sandbox before it runs (the driver's, not the command's)."""


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry under ``folder`` (not following links) with a checksum of a file's content."""
    found = {}
    for root, dirs, names in os.walk(folder):
        for name in dirs + names:
            path = Path(root) / name
            key = str(path.relative_to(folder))
            if path.is_symlink() or not path.is_file():
                found[key] = "dir" if path.is_dir() else "other"
            else:
                found[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


def make_sandbox(folder: Path) -> None:
    """The user's files the cases must leave alone, and ``s.yaml`` (a 5 ms step response)."""
    step = (ROOT / "scenarios" / "step_response.yaml").read_text()
    (folder / "s.yaml").write_text(re.sub(r"^stop_time: .*$", "stop_time: 5 ms", step, flags=re.M))
    home = folder / "home"
    for sub in ("myfmus", "corrupt", "empty", "look-alike", "marker", ".x.incomplete-4194999"):
        (home / sub).mkdir(parents=True)
    (home / "notes.txt").write_text("the user's notes")
    fmus = ROOT / "build" / "fmus"
    shutil.copy2(fmus / "Line.fmu", home / "myfmus" / "Line.fmu")
    (home / "myfmus" / "README.txt").write_text("my own FMUs")
    data = (fmus / "Cylinder.fmu").read_bytes()
    (home / "corrupt" / "Cylinder.fmu").write_bytes(data[: len(data) // 3])
    (home / "corrupt" / "junk.fmu").write_bytes(b"junk")
    (home / "look-alike" / "run.json").write_text(json.dumps({"scenario": "x.yaml", "steps": 1, "versions": {}}))
    (home / "look-alike" / "results.csv").write_text("time\n0\n")
    (home / "marker" / ".servo-line-result.json").write_text(json.dumps({"tool": "servo-line orchestrate",
                                                                         "files": {"data.csv": 5}}))
    (home / "marker" / "data.csv").write_text("1,2,3")
    (home / ".x.incomplete-4194999" / "results.csv").write_text("the user's")
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert cli.main(["run", str(folder / "s.yaml"), "--out", str(home / "earlier")]) == 0
    shutil.copytree(home / "earlier", home / "earlier-copy")
    shutil.rmtree(home / "earlier")


def fake_scheduler() -> str:
    """A TCP server on 127.0.0.1 that answers every connection with text: not a Dask scheduler."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)

    def serve():
        while True:
            connection, _ = server.accept()
            with contextlib.suppress(OSError):
                connection.sendall(b"HTTP/1.0 200 OK\r\n\r\n" + os.urandom(64) + b"\xff" * 64)
                connection.close()

    threading.Thread(target=serve, daemon=True).start()
    return f"tcp://127.0.0.1:{server.getsockname()[1]}"


def check(rc: int, out: str, err: str) -> str | None:
    """What is wrong with a case's exit code and messages, or ``None``."""
    if "Traceback" in err or "Traceback" in out:
        return "traceback"
    said = ("warning:", "FMUs in ", "built ", "  ", "usage:")  # not the errors
    lines = [line for line in err.splitlines() if line.strip()]
    if rc == 0:
        return None
    if rc == 2:
        if any(ARGPARSE.match(line) for line in lines):
            return None
        errors = [line for line in lines if not line.startswith(said[:3])]
        if not errors or not errors[0].startswith("error: the scenario has"):
            return f"exit 2 without the problem list: {errors[:2]}"
        bad = [line for line in errors[1:] if not LOCATED.match(line)]
        return f"a problem without its place: {bad[0]!r}" if bad else None
    if rc == 1:
        errors = [line for line in lines if line.startswith("error:")]  # after what the command said it does
        if errors and (SIMULATION.match(errors[0]) or ANALYSIS.match(errors[0])):
            return None
        return None if re.search(r"\d+ points, \d+ ok, \d+ failed", out) else \
            f"exit 1 without instance and time: {errors[:2]}"
    return f"exit {rc}"


def strict_json(text: str):
    def refuse(constant):
        raise ValueError(f"{constant} in JSON")

    return json.loads(text, parse_constant=refuse)


def check_outputs(sandbox: Path, case, rc: int, before: dict[str, str]) -> str | None:
    """Nothing but the case's outputs changed; what it wrote is wholly the tool's; results finite."""
    allowed = [Path(p).parts[0] for p in case.outputs]
    after = {k: v for k, v in snapshot(sandbox).items()
             if Path(k).parts[0] not in allowed and k not in SCRATCH}
    expected = {k: v for k, v in before.items() if Path(k).parts[0] not in allowed and k not in SCRATCH}
    if after != expected:
        changed = sorted(set(after.items()) ^ set(expected.items()))
        return f"files outside the result changed: {[k for k, _ in changed][:5]}"
    for output in case.outputs:
        path = sandbox / output
        try:
            os.lstat(path)
        except OSError:  # absent, or a name the file system refuses
            continue
        if path.is_file() and not written_here(path):
            return f"{output} is not wholly the tool's export"
        if not path.exists() or not path.is_dir():
            continue
        if (path / build_fmus.MANIFEST).exists():
            if not build_fmus.built_here(path):
                return f"{output} is not wholly a build's: {sorted(os.listdir(path))[:5]}"
            continue
        if trusted_marker(path) is None or foreign_files(path) != ([], []):
            return f"{output} is not wholly the tool's: {foreign_files(path)}"
        for found in path.rglob("*.json"):
            try:
                strict_json(found.read_text())
            except ValueError as e:
                return f"{found.relative_to(sandbox)} is not strict JSON: {e}"
        csv = path / "results.csv"
        if rc == 0 and csv.is_file():
            data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
            if not np.all(np.isfinite(data)):
                return "non-finite results with exit 0"
    return None


def run_case(rng: random.Random, sandbox: Path, fake: str, n: int) -> dict:
    for name in SCRATCH:
        (sandbox / name).unlink(missing_ok=True)
    before = snapshot(sandbox)
    temporary = set(os.listdir(tempfile.gettempdir()))
    case = fuzz_cases.make(rng, sandbox, fake)
    out, err = io.StringIO(), io.StringIO()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    started = time.perf_counter()
    faulthandler.dump_traceback_later(HANG_SECONDS, exit=True)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = cli.main(case.args)
    except SystemExit as e:  # argparse's usage errors
        rc = e.code if isinstance(e.code, int) else 2
    except BaseException:  # noqa: BLE001 - what the fuzz looks for
        rc = -1
        err.write("Traceback (escaped cli.main):\n" + traceback.format_exc())
    finally:
        faulthandler.cancel_dump_traceback_later()
    seconds = time.perf_counter() - started
    grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss) / 1024
    problem = check(rc, out.getvalue(), err.getvalue()) or check_outputs(sandbox, case, rc, before)
    cache = f"servo-line-{os.getpid()}-fmus-"  # the FMUs this process unzipped once, kept for its next runs
    left = [e for e in set(os.listdir(tempfile.gettempdir())) - temporary
            if e.startswith("servo-line-") and not e.startswith(cache)]
    if problem is None and left:
        problem = f"left in the temporary directory: {left[:3]}"
    if problem is None and seconds > CASE_SECONDS:
        problem = f"took {seconds:.1f} s"
    if problem is None and grown > CASE_MB:
        problem = f"peak memory grew by {grown:.0f} MB"
    for output in {Path(p).parts[0] for p in case.outputs}:  # with the parent folders the command made
        path = sandbox / output
        with contextlib.suppress(OSError):
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            elif os.path.lexists(path):
                path.unlink()
    return {"case": n, "strategy": case.strategy, "args": case.args, "rc": rc, "seconds": seconds,
            "problem": problem, "stderr": err.getvalue()[-2000:] if problem else "",
            "input": case.data[:3000].decode("utf-8", "replace") if problem else ""}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--strategies", default=",".join(fuzz_cases.STRATEGIES),
                        help="the strategies to draw from, comma-separated (default: all)")
    args = parser.parse_args(argv)
    chosen = args.strategies.split(",")
    unknown = sorted(set(chosen) - set(fuzz_cases.STRATEGIES))
    if unknown:
        parser.error(f"unknown strategies {unknown}; strategies: {', '.join(fuzz_cases.STRATEGIES)}")
    fuzz_cases.STRATEGIES = {k: v for k, v in fuzz_cases.STRATEGIES.items() if k in chosen}
    rng = random.Random(args.seed)
    outcomes: dict[str, dict[str, int]] = {}
    failures, slowest = [], (0.0, None)
    fake = fake_scheduler()
    with tempfile.TemporaryDirectory(prefix="fuzz-sandbox-") as tmp:
        sandbox = Path(tmp) / "sandbox"
        sandbox.mkdir()
        private = Path(tmp) / "tmp"  # the commands' temporary directory, which no other process uses
        private.mkdir()
        os.environ["TMPDIR"] = tempfile.tempdir = str(private)
        make_sandbox(sandbox)
        os.chdir(sandbox)
        for n in range(args.cases):
            case = run_case(rng, sandbox, fake, n)
            counts = outcomes.setdefault(case["strategy"], {})
            counts[str(case["rc"])] = counts.get(str(case["rc"]), 0) + 1
            if case["seconds"] > slowest[0]:
                slowest = (case["seconds"], case["case"])
            if case["problem"]:
                failures.append(case)
                print(json.dumps(case), flush=True)
        os.chdir(ROOT)
    summary = {"cases": args.cases, "seed": args.seed, "outcomes": outcomes, "failures": len(failures),
               "slowest_s": round(slowest[0], 3), "slowest_case": slowest[1],
               "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}
    print(json.dumps(summary), flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
