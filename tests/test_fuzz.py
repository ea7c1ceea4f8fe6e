"""The fuzz test (tests/fuzz.py) in the suite: a few hundred seeded cases of every strategy
(tests/fuzz_cases.py), each ending with exit 0 and finite results, exit 2 and located problems,
or exit 1 with instance and time; never a traceback, never a file touched outside its result,
never more than a few seconds. Thousands more are run by hand (the closing notes of issues 11 and
19 say how many)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import ROOT
from fuzz_cases import STRATEGIES

CASES = int(os.environ.get("SERVO_FUZZ_CASES", "300"))


def test_fuzzed_commands_never_crash_hang_or_touch_the_users_files(fmu_dir):
    done = subprocess.run([sys.executable, str(ROOT / "tests" / "fuzz.py"), "--cases", str(CASES), "--seed", "2026"],
                          cwd=ROOT, capture_output=True, text=True, timeout=1800)
    lines = done.stdout.splitlines()
    assert lines, done.stderr[-3000:]
    summary = json.loads(lines[-1])
    print(f"\n  fuzz: {summary}")
    assert done.returncode == 0 and summary["failures"] == 0, "\n".join(lines[:-1])[:5000]
    assert summary["cases"] == CASES and summary["slowest_s"] < 10
    assert set(summary["outcomes"]) == set(STRATEGIES)  # every strategy drawn
    ran = sum(counts.get("0", 0) for counts in summary["outcomes"].values())
    assert ran > CASES // 25  # enough of them run, their results checked finite and wholly the tool's
