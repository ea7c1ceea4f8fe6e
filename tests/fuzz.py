"""Fuzzing ``orchestrate``: seeded mutations of the shipped scenarios and of ``--set`` values.

    python tests/fuzz.py --cases 5000 --seed 1            # by hand; tests/test_fuzz.py runs a few hundred

Each case mutates a shipped scenario's text (a value replaced by one from :data:`VALUES`, a line
deleted, doubled, swapped, re-indented or cut, a key misspelt, bytes that are not UTF-8 put in)
and adds random ``--set`` changes, then runs ``orchestrate validate`` or ``orchestrate run`` on
it in this process. What must hold for every case:

- exit 0 and, for a run, a ``results.csv`` whose every value is finite; or exit 2 with every
  problem located (a file with its line, or the option it came from); or exit 1 with the
  simulation error's instance and time (a value in range that makes a component fail when it
  steps, such as a mass of a microgram);
- no traceback, no exception escaping ``cli.main``;
- at most :data:`CASE_SECONDS` of wall time (a case that hangs is killed after
  :data:`HANG_SECONDS` and reported).

It prints one line per failing case and a JSON summary as its last line (cases, outcomes,
failures, the slowest case, the process's peak RSS).
"""

from __future__ import annotations

import argparse
import contextlib
import faulthandler
import io
import json
import random
import re
import resource
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator import cli  # noqa: E402

SCENARIOS = ["step_response.yaml", "pulse_test.yaml", "pid_velocity.yaml", "vss_position.yaml", "lumped_lines.yaml",
             "rig_position.yaml", "pid_position.yaml"]
CASE_SECONDS = 10.0
HANG_SECONDS = 120
MAX_STEPS = 1500
"""Runs are capped here (``--set max_steps``), so that a case that runs stays short."""
VALUES = [
    "0", "-1", "1", "2", "4", "7", "100000000", "-5", "3.5", "1e300", "-1e-300", "1.0e+300", "1.0e-300", ".nan",
    ".inf", "-.inf", "1e6 s", "1 s", "20 ms", "57 us", "1 ns", "1 ms", "0.5 us", "10 in", "100 in", "-10 in", "0 in",
    "10 psi", "500 psi", "1e300 psi", "-500 psi", "5 mA", "1e300 mA", "-20 mA", "0.5 in^3", "0.5 (in^3", "0.5 in^3)",
    "__import__('os') in", "10**400 in", "9**9**9 in", "1e15 m", "1e-15 kg", "100 lb", "1e-12 m", "2 kHz", "3 m/s",
    "12.98 mA/(in/s)", "6.25 mA/in", "1 furlong", "10 furlongz", "'10 in'", "''", "\"\"", "' '", "[1, 2]", "{a: 1}",
    "[[[[[[[]]]]]]]", "*nope", "&x 3", "!!python/object/apply:os.system ['true']", "!!binary aGVsbG8=", "null",
    "~", "yes", "no", "true", "auto", "steady", "unsteady", "none", "zielke", "trikha", "step", "sine", "trapezoid",
    "ramp", "constant", "incremental", "positional", "error", "measurement", "\"\\x00\"", "é", "∞ in", "x" * 3000,
    "2024-01-01", "0x1F", "0o17", "1_000", "+5", "5e", "e5", "1e", ".", "-", "%", "@", "`", "|", ">",
]
PLAUSIBLE = ["5 mA", "10 mA", "-10 mA", "20 mA", "20 in", "100 in", "200 in", "0.125 in", "1 in", "1", "2", "8",
             "16", "0", "unsteady", "none", "steady", "trikha", "sine", "ramp", "trapezoid", "step", "200 psi",
             "1000 psi", "50 kg", "1 kg", "0.2", "0.01", "1 ms", "0.1 ms", "26 ms", "2 in^3", "0.01 s", "10 ms",
             "positional", "error", "3", "0.5 mm/s", "1e-9 m3/(s*Pa)"]
"""Values a user might well set: most of them run."""
KEYS = ["length", "diameter", "sections", "friction", "weighting", "time_step", "thesis_grid_step", "initial_pressure",
        "amplitude", "kind", "offset", "period", "start_time", "supply_pressure", "port_volume_A", "mass",
        "friction_coefficient", "chamber_volume_A", "stroke", "Kp", "Ki", "Kd", "sample_time", "saturation", "form",
        "order", "c1", "noise_std", "noise_seed", "volume", "pressure", "flow", "bulk_modulus", "nope"]
TOP_KEYS = ["stop_time", "start_time", "step", "output_interval", "max_steps", "description"]
LOCATED = re.compile(r"^  (?:\S+\.(?:ya?ml|json)(?::\d+)?(?: \S.*)?|--[\w-]+(?: .*)?|-o .*): .+")
SIMULATION = re.compile(r"^error: the simulation failed: \w+ at t = [-+0-9.e]+ s: .+")


def _instances(text: str) -> list[str]:
    found = re.findall(r"^  (\w+):", text, flags=re.M)
    return found or ["valve"]


def mutate(rng: random.Random, text: str) -> bytes:
    """One to three random edits of a scenario's text (see the module docstring)."""
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        kind = rng.random()
        k = rng.randrange(len(lines)) if lines else 0
        if kind < 0.45 and lines:
            candidates = [i for i, line in enumerate(lines) if re.match(r"^\s*[-\w.]+:\s*\S", line)]
            if candidates:
                i = rng.choice(candidates)
                head = re.match(r"^(\s*[-\w.]+:\s*)", lines[i]).group(1)
                lines[i] = head + rng.choice(VALUES)
        elif kind < 0.52 and lines:
            del lines[k]
        elif kind < 0.58 and lines:
            lines.insert(k, lines[k])
        elif kind < 0.63 and len(lines) > 1:
            j = rng.randrange(len(lines))
            lines[k], lines[j] = lines[j], lines[k]
        elif kind < 0.70 and lines:
            lines[k] = " " * rng.randint(0, 3) + lines[k].lstrip() if rng.random() < 0.5 else "  " + lines[k]
        elif kind < 0.76 and lines:
            m = re.match(r"^(\s*)(\w{3,})(:.*)$", lines[k])
            if m:
                key = list(m.group(2))
                a = rng.randrange(len(key) - 1)
                key[a], key[a + 1] = key[a + 1], key[a]
                lines[k] = m.group(1) + "".join(key) + m.group(3)
        elif kind < 0.82 and lines:
            m = re.search(r"\[(\w+\.\w+(?:\.\w+)?), (\w+\.\w+(?:\.\w+)?)\]", lines[k])
            if m:
                ref = rng.choice(["valve.A", "valve.B", "valve.i", "line_a.a", "line_a.b", "cylinder.A", "signal.y",
                                  "cylinder.v", "nothing.x", "valve.A.p", m.group(1)])
                lines[k] = lines[k].replace(m.group(2), ref, 1)
        elif kind < 0.88:
            lines.insert(k, rng.choice(["x: 1", "components: {}", "- [a.b, c.d]", "record: 5", "plant: {numerator: "
                                        "[1], denominator: [1, 2]}", "output_interval: 1 ms", "max_steps: 10",
                                        "description: " + "y" * rng.choice([10, 2500]), "&a b: *a", "? [1, 2]\n: 3"]))
        elif kind < 0.93:
            cut = rng.randrange(max(1, len("\n".join(lines))))
            return "\n".join(lines)[:cut].encode()
        else:
            data = "\n".join(lines).encode()
            at = rng.randrange(len(data) + 1)
            junk = rng.choice([b"\xff\xfe", b"\xe9", b"\x00", b"\xef\xbb\xbf", b"\t", b"\r", b"\x1b[31m", b"\xc3"])
            return data[:at] + junk + data[at:]
    return "\n".join(lines).encode()


def overrides(rng: random.Random, text: str) -> list[str]:
    found = []
    for _ in range(rng.choice([0, 0, 1, 1, 2, 3])):
        value = rng.choice(PLAUSIBLE if rng.random() < 0.5 else VALUES)
        if rng.random() < 0.2:
            found.append(f"{rng.choice(TOP_KEYS)}={value}")
        else:
            found.append(f"{rng.choice(_instances(text))}.{rng.choice(KEYS)}={value}")
    if rng.random() < 0.05:
        found.append(rng.choice(["nonsense", "a.b.c=1", "=5", "valve.=1", ".x=1", "line_a.length="]))
    return found


def check(rc: int, out: str, err: str, folder: Path | None) -> str | None:
    """What is wrong with a case's outcome, or ``None``."""
    if "Traceback" in err or "Traceback" in out:
        return "traceback"
    if rc == 0:
        if folder is not None:
            data = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1, ndmin=2)
            if not np.all(np.isfinite(data)):
                return "non-finite results with exit 0"
        return None
    said = ("warning:", "FMUs in ", "built ")  # not the errors
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(said)]
    if rc == 2:
        if not lines or not lines[0].startswith("error: the scenario has"):
            return f"exit 2 without the problem list: {lines[:2]}"
        bad = [line for line in lines[1:] if not LOCATED.match(line)]
        return f"a problem without its place: {bad[0]!r}" if bad else None
    if rc == 1:
        return None if lines and SIMULATION.match(lines[0]) else f"exit 1 without instance and time: {lines[:2]}"
    return f"exit {rc}"


def run_case(rng: random.Random, work: Path, n: int) -> dict:
    name = rng.choice(SCENARIOS)
    text = (ROOT / "scenarios" / name).read_text()
    text = re.sub(r"^stop_time: .*$", "stop_time: 20 ms", text, flags=re.M)
    data = mutate(rng, text) if rng.random() < 0.7 else text.encode()  # else only --set changes
    path = work / f"case-{n}.yaml"
    path.write_bytes(data)
    sets = overrides(rng, text)
    command = "run" if rng.random() < 0.4 else "validate"
    args = [command, str(path)] + [a for s in sets for a in ("--set", s)]
    folder = None
    if command == "run":
        folder = work / f"out-{n}"
        args += ["--set", f"max_steps={MAX_STEPS}", "--out", str(folder)]
    out, err = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    faulthandler.dump_traceback_later(HANG_SECONDS, exit=True)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = cli.main(args)
    except BaseException:  # noqa: BLE001 - what the fuzz looks for
        rc = -1
        err.write("Traceback (escaped cli.main):\n" + traceback.format_exc())
    finally:
        faulthandler.cancel_dump_traceback_later()
    seconds = time.perf_counter() - started
    problem = check(rc, out.getvalue(), err.getvalue(), folder if rc == 0 else None)
    if problem is None and seconds > CASE_SECONDS:
        problem = f"took {seconds:.1f} s"
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
    return {"case": n, "scenario": name, "args": args[2:], "rc": rc, "seconds": seconds, "problem": problem,
            "stderr": err.getvalue()[-2000:] if problem else "", "input": data[:3000].decode("utf-8", "replace")
            if problem else ""}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    outcomes: dict[str, int] = {}
    failures, slowest = [], (0.0, None)
    with tempfile.TemporaryDirectory(prefix="servo-line-fuzz-") as tmp:
        for n in range(args.cases):
            case = run_case(rng, Path(tmp), n)
            outcomes[str(case["rc"])] = outcomes.get(str(case["rc"]), 0) + 1
            if case["seconds"] > slowest[0]:
                slowest = (case["seconds"], case["case"])
            if case["problem"]:
                failures.append(case)
                print(json.dumps(case), flush=True)
    summary = {"cases": args.cases, "seed": args.seed, "outcomes": outcomes, "failures": len(failures),
               "slowest_s": round(slowest[0], 3), "slowest_case": slowest[1],
               "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}
    print(json.dumps(summary), flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
