"""Measured records: CSV files of a time column and named columns, each with its unit.

A record is a header row, then rows of numbers; each column's unit in its header
(``velocity [in/s]``) or given beside the file; the time column (``time`` unless named) in
seconds or another unit of time, increasing from row to row. :func:`read_record` checks every
row and locates each problem (file, line, column).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import Location, Problem, ScenarioError
from ..core.reading import read_text
from ..core.units import Unit, UnitProblem, to_si

SECOND = Unit("s", (("s", 1),))
MAX_RECORD_BYTES = 64 << 20
"""A record's largest size: a million rows of a few columns."""


@dataclass(frozen=True)
class Record:
    """A measured record: ``time`` [s] and each column's values in the unit of ``units``."""
    path: Path
    time: np.ndarray
    columns: dict
    units: dict


HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?\s*$")
"""A record's column header: ``velocity [in/s]`` or ``velocity``."""


def read_record(file: Path, time: str = "time", units: dict | None = None) -> Record:
    """Read a record (module docstring): every row checked, the time in seconds.

    Raises
    ------
    ScenarioError
        Locating each problem: the file, a header without a unit, a cell that is not a finite
        number, a missing time column, time that does not increase.
    """
    source, units = str(file), dict(units or {})
    rows = list(csv.reader(io.StringIO(read_text(file, "record", MAX_RECORD_BYTES))))
    if len(rows) < 3:
        raise ScenarioError([Problem(Location(source, None, ""), "a record is a header row and at least two rows "
                                                                 "of numbers")])
    names, problems = [], []
    for k, cell in enumerate(rows[0]):
        match = HEADER.match(cell)
        name = match.group("name") if match else cell.strip()
        if match and match.group("unit") is not None:
            units.setdefault(name, match.group("unit").strip())
        names.append(name)
    if time not in names:
        raise ScenarioError([Problem(Location(source, 1, ""), f"no time column {time!r}; the columns are "
                                                              f"{', '.join(map(repr, names))}")])
    values = np.full((len(rows) - 1, len(names)), np.nan)
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(names):
            problems.append(Problem(Location(source, i, ""), f"{len(row)} cells, the header has {len(names)}"))
            continue
        for k, cell in enumerate(row):
            try:
                values[i - 2, k] = float(cell)
            except ValueError:
                pass
            if not math.isfinite(values[i - 2, k]):
                problems.append(Problem(Location(source, i, names[k]), f"{cell.strip()[:40]!r} is not a finite number"))
        if len(problems) > 20:
            break
    if problems:
        raise ScenarioError(problems[:20])
    t = values[:, names.index(time)] * factor(units.get(time, "s"), SECOND, Location(source, 1, time))
    steps = np.diff(t)
    if not np.all(steps > 0):
        i = int(np.argmax(~(steps > 0)))
        raise ScenarioError([Problem(Location(source, i + 3, time), f"time {t[i + 1]:g} s after {t[i]:g} s: the "
                                                                    f"time must increase from row to row")])
    return Record(file, t, {n: values[:, k] for k, n in enumerate(names) if n != time}, units)


def factor(unit: str, target: Unit, where: Location) -> float:
    """How many ``target`` one ``unit`` is (``in/s`` to m/s: 0.0254)."""
    try:
        return to_si(f"1 {unit}", target)
    except UnitProblem as e:
        raise ScenarioError([Problem(where, f"unit {unit!r}: {e}")]) from None
