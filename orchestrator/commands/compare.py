"""``orchestrate compare FILE``: the cases of a comparison file (open loop, PID, VSS, ...) on one figure,
with a table of response metrics (:mod:`orchestrator.analyses.comparison`)."""

from __future__ import annotations

import json
from pathlib import Path

from . import add_backend, add_fmu_dir, claim, commit, say

NAME = "compare"
HELP = ("run the cases of a comparison file (open loop, PID, VSS, ...) and plot them together with a table of "
        "response metrics")
ORDER = 50


def add_arguments(p) -> None:
    p.add_argument("comparison", type=Path, help="comparison YAML file (cases: {NAME: {scenario: FILE}})")
    add_fmu_dir(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<file name>)")
    add_backend(p)


def run(args) -> int:
    from ..analyses import comparison as compare

    out = args.out if args.out is not None else Path("results") / args.comparison.stem
    folder = claim(out, "compare")
    comparison = compare.load(args.comparison)
    say(f"{args.comparison}: {len(comparison.cases)} cases")
    rows = compare.run(comparison, folder.path, args.fmu_dir, args.backend, say=say)
    unit = json.loads((folder.path / "compare.json").read_text())["unit"]
    out = commit(folder, out)
    print(f"{args.comparison}: {comparison.variable}")
    print(compare.table(rows, unit))
    print(f"results: {out}/ (compare.png, compare.csv, compare.json, one folder per case)")
    return 0
