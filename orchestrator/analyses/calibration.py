"""``orchestrate calibrate``'s file: the cases, their measured records and the parameters to fit.

A calibration file names one or more cases that share the fitted parameters::

    description: The rig's velocity responses to a 2.5 mA step, 10- and 100-inch lines
    cases:
      10 in:
        scenario: rig_velocity.yaml            # relative to this file
        set: {signal.start_time: 35 ms}        # the case's own changes, as --set
        record: records/rig_velocity_10in.csv  # or {file: FILE, time: COLUMN, units: {COLUMN: UNIT}}
        compare:                               # recorded output: the column it is compared with
          cylinder.v: {column: velocity, weight: 1, window: [0 s, 0.5 s]}
        step_at: 35 ms                         # optional: the input steps there (a second-order model of each)
    parameters:                                # INSTANCE.PARAMETER: start, bounds, scale
      valve.orifice_width: {start: 0.05 in, bounds: [0.005 in, 0.6 in], scale: log}
      line_a.viscosity: {start: 0.02 Pa*s, bounds: [0.005 Pa*s, 1 Pa*s], scale: log, also: [line_b.viscosity]}
    delay: {start: 0 ms, bounds: [0 ms, 50 ms]}  # optional: a pure delay of every case's response
    goal: 5 %                                  # the largest NRMSE of a good fit (default 5 %)

A record is a CSV file: a header row, then numbers; each column's unit in its header
(``velocity [in/s]``) or in ``units``; the time column (``time`` unless named) increasing. Each
compared output is measured in the column's unit, converted to the output's (a unit of another
dimension is refused), within its window (default: the whole record). A case runs to the end of
its last window. :func:`load` reads the file and the records and checks everything it can without
the FMUs; :func:`~orchestrator.analyses.calibration_fit.resolve` checks the parameters and outputs
against the cases' systems.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import Location, Problem, ScenarioError
from ..core.output import name_problem
from ..core.reading import line_of, read_yaml, unknown_keys
from ..core.schema import Value
from ..core.units import Unit, UnitProblem, to_si
from .records import SECOND, Record, read_record

KEYS = ("description", "cases", "parameters", "delay", "goal")
CASE_KEYS = ("scenario", "set", "record", "compare", "step_at")
RECORD_KEYS = ("file", "time", "units")
COMPARE_KEYS = ("column", "weight", "window")
PARAMETER_KEYS = ("start", "bounds", "scale", "also")
SCALES = ("linear", "log")
RATIO = Unit("1")
DEFAULT_GOAL = 0.05
"""The largest NRMSE of a good fit (5 %)."""


@dataclass(frozen=True)
class Compared:
    """A recorded output (``cylinder.v``) compared with a record's column, weighted, in a window [s]."""
    output: str
    column: str
    weight: float
    window: tuple[float, float]
    where: Location


@dataclass(frozen=True)
class Case:
    label: str
    scenario: Path
    changes: tuple
    """The case's ``set:``, ``(INSTANCE.PARAM, Value)`` pairs."""
    record: Record
    compared: tuple[Compared, ...]
    where: Location
    step_at: float | None = None
    """[s] where the case's input steps, if it does: the report then identifies a second-order
    model of each measured and fitted response
    (:func:`~orchestrator.analyses.system_identification.second_order_step`)."""

    @property
    def end(self) -> float:
        """[s] where the case's run must reach: the end of its last window."""
        return max(c.window[1] for c in self.compared)


@dataclass(frozen=True)
class Free:
    """A parameter to fit (``valve.orifice_width``), its start and bounds in SI, its scale."""
    target: str
    start: float
    lower: float
    upper: float
    log: bool
    where: Location
    unit: str = ""
    also: tuple[str, ...] = ()
    """Other parameters set to the same value (``line_b.viscosity`` beside ``line_a.viscosity``)."""

    @property
    def targets(self) -> tuple[str, ...]:
        """Every parameter the value is set to."""
        return (self.target,) + self.also

    def to_x(self, value: float) -> float:
        """``value`` on the fit's scale, 0 at :attr:`lower` and 1 at :attr:`upper`."""
        if self.log:
            return math.log(value / self.lower) / math.log(self.upper / self.lower)
        return (value - self.lower) / (self.upper - self.lower)

    def from_x(self, x: float) -> float:
        """The value at ``x`` on the fit's scale (:meth:`to_x`)."""
        x = min(max(float(x), 0.0), 1.0)
        if self.log:
            return self.lower * (self.upper / self.lower) ** x
        return self.lower + x * (self.upper - self.lower)

    def slope(self, value: float) -> float:
        """d value / dx at ``value``."""
        return value * math.log(self.upper / self.lower) if self.log else self.upper - self.lower


@dataclass(frozen=True)
class Calibration:
    path: Path
    cases: tuple[Case, ...]
    parameters: tuple[Free, ...]
    delay: Free | None = None
    goal: float = DEFAULT_GOAL
    description: str = ""


def load(path: Path) -> Calibration:
    """Read a calibration file and its records; raise :class:`ScenarioError` with every problem."""
    source = str(path)
    data, problems, _ = read_yaml(path, "calibration")
    if not isinstance(data, dict):
        raise ScenarioError([Problem(Location(source, 1, ""), "a calibration file is a mapping with 'cases' and "
                                                              "'parameters'")])
    problems.extend(unknown_keys(data, KEYS, source))
    cases = _cases(data, path, problems)
    raw = data.get("parameters")
    if not isinstance(raw, dict) or not raw:
        problems.append(Problem(_at(data, "parameters", source), "missing: a mapping INSTANCE.PARAMETER: {start: "
                                                                 "VALUE, bounds: [LOW, HIGH], scale: linear|log}"))
        raw = {}
    parameters = tuple(f for f in (_free(str(k), v, _at(raw, k, source, "parameters."), problems)
                                   for k, v in raw.items()) if f is not None)
    for target in parameters:
        if target.target.count(".") != 1:
            problems.append(Problem(target.where, "a parameter to fit is INSTANCE.PARAMETER, e.g. valve.orifice_width"))
    delay = None
    if data.get("delay") is not None:
        delay = _free("delay", data["delay"], _at(data, "delay", source), problems, SECOND, default_scale="linear")
        if delay is not None and delay.lower < 0:
            problems.append(Problem(delay.where, f"bounds from {delay.lower:g} s: a delay is not negative"))
    goal = DEFAULT_GOAL
    if "goal" in data:
        goal = _quantity(data["goal"], RATIO, _at(data, "goal", source), problems, "a fraction such as 5 % or 0.05")
        if goal is not None and not 0 < goal < 1:
            problems.append(Problem(_at(data, "goal", source), f"{data['goal']!r}: the goal is an NRMSE above 0 and "
                                                               f"below 100 %"))
    if problems:
        raise ScenarioError(problems)
    return Calibration(path, tuple(cases), parameters, delay, goal if goal is not None else DEFAULT_GOAL,
                       str(data.get("description", "")))


def _at(mapping, key, source: str, prefix: str = "") -> Location:
    return Location(source, line_of(mapping, key), f"{prefix}{key}")


def _cases(data: dict, path: Path, problems: list) -> list[Case]:
    source, cases = str(path), []
    raw = data.get("cases")
    if not isinstance(raw, dict) or not raw:
        problems.append(Problem(_at(data, "cases", source), "missing: a mapping of case names to {scenario: FILE, "
                                                            "record: FILE, compare: {OUTPUT: {column: NAME}}}"))
        return cases
    for label, spec in raw.items():
        where = _at(raw, label, source, "cases.")
        bad_name = name_problem(str(label))
        if bad_name:
            problems.append(Problem(where, f"the case name {str(label)[:80]!r} {bad_name} (it names the case's files)"))
            continue
        prefix = f"cases.{label}."
        if not isinstance(spec, dict) or not isinstance(spec.get("scenario"), str):
            problems.append(Problem(where, "each case is {scenario: FILE, record: FILE, compare: {...}} with an "
                                           "optional set: {INSTANCE.PARAM: VALUE}"))
            continue
        problems.extend(unknown_keys(spec, CASE_KEYS, source, prefix))
        scenario = (path.parent / spec["scenario"]).resolve()
        if not scenario.is_file():
            problems.append(Problem(_at(spec, "scenario", source, prefix),
                                    f"no scenario file {spec['scenario']!r} (relative to {path.parent})"))
        sets = spec.get("set") or {}
        if not isinstance(sets, dict):
            problems.append(Problem(_at(spec, "set", source, prefix), "a mapping INSTANCE.PARAM: VALUE"))
            sets = {}
        changes = tuple((str(k), Value(v, _at(sets, k, source, prefix + "set."))) for k, v in sets.items())
        record = _record(spec.get("record"), path, _at(spec, "record", source, prefix), problems)
        compared = _compared(spec, record, source, prefix, problems)
        step_at = None
        if "step_at" in spec:
            step_at = _quantity(spec["step_at"], SECOND, _at(spec, "step_at", source, prefix), problems,
                                "the time the input steps, e.g. 35 ms")
        if record is not None and compared:
            cases.append(Case(str(label), scenario, changes, record, compared, where, step_at))
    return cases


def _record(spec, path: Path, where: Location, problems: list) -> Record | None:
    """The case's record read and checked, or None (its problems added)."""
    if isinstance(spec, str):
        spec = {"file": spec}
    if not isinstance(spec, dict) or not isinstance(spec.get("file"), str):
        problems.append(Problem(where, "missing: the measured record, a CSV FILE or {file: FILE, time: COLUMN, "
                                       "units: {COLUMN: UNIT}}"))
        return None
    problems.extend(unknown_keys(spec, RECORD_KEYS, where.source, where.path + "."))
    units = spec.get("units") or {}
    if not isinstance(units, dict) or not all(isinstance(u, str) for u in units.values()):
        problems.append(Problem(where, "units is a mapping COLUMN: UNIT, e.g. {velocity: in/s}"))
        units = {}
    file = (path.parent / spec["file"]).resolve()
    try:
        return read_record(file, str(spec.get("time", "time")), {str(k): v for k, v in units.items()})
    except ScenarioError as e:
        problems.extend(e.problems)
        return None


def _compared(spec: dict, record: Record | None, source: str, prefix: str, problems: list) -> tuple[Compared, ...]:
    raw = spec.get("compare")
    where = _at(spec, "compare", source, prefix)
    if not isinstance(raw, dict) or not raw:
        problems.append(Problem(where, "missing: the outputs compared, {OUTPUT: {column: NAME, weight: 1, "
                                       "window: [FROM, TO]}}"))
        return ()
    out = []
    for output, item in raw.items():
        at = _at(raw, output, source, prefix + "compare.")
        item = {"column": item} if isinstance(item, str) else item
        if not isinstance(item, dict) or not isinstance(item.get("column"), str):
            problems.append(Problem(at, "each compared output is {column: NAME} with an optional weight and window"))
            continue
        problems.extend(unknown_keys(item, COMPARE_KEYS, source, f"{at.path}."))
        if str(output).count(".") != 1:
            problems.append(Problem(at, "a compared output is INSTANCE.VARIABLE, e.g. cylinder.v"))
        weight = item.get("weight", 1)
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not 0 < weight < math.inf:
            problems.append(Problem(_at(item, "weight", source, f"{at.path}."), f"{weight!r}: a weight is a number "
                                                                                f"above 0"))
        if record is None:
            continue
        if item["column"] not in record.columns:
            problems.append(Problem(_at(item, "column", source, f"{at.path}."),
                                    f"no column {item['column']!r} in {record.path.name}; its columns are "
                                    f"{', '.join(map(repr, record.columns))}"))
            continue
        window = _window(item, record, source, f"{at.path}.", problems)
        if window is not None:
            out.append(Compared(str(output), item["column"], float(weight), window, at))
    return tuple(out)


def _window(item: dict, record: Record, source: str, prefix: str, problems: list):
    """The window [s] within the record, at least three samples long, or None."""
    if "window" not in item:
        return float(record.time[0]), float(record.time[-1])
    where = _at(item, "window", source, prefix)
    raw = item["window"]
    if not isinstance(raw, list) or len(raw) != 2:
        problems.append(Problem(where, "a window is [FROM, TO], e.g. [0 s, 0.5 s]"))
        return None
    ends = [_quantity(v, SECOND, where, problems, "a time such as 0.5 s") for v in raw]
    if None in ends:
        return None
    inside = np.count_nonzero((record.time >= ends[0]) & (record.time <= ends[1]))
    if not ends[0] < ends[1] or inside < 3:
        problems.append(Problem(where, f"[{ends[0]:g} s, {ends[1]:g} s] holds {inside} of the record's samples "
                                       f"({record.time[0]:g} s to {record.time[-1]:g} s); a window holds at least 3"))
        return None
    return float(ends[0]), float(ends[1])


def _quantity(raw, unit: Unit, where: Location, problems: list, what: str) -> float | None:
    """``raw`` in ``unit``'s SI value, or None with the problem added."""
    try:
        return to_si(raw, unit)
    except UnitProblem as e:
        problems.append(Problem(where, f"{e} ({what})"))
        return None


def _free(target: str, spec, where: Location, problems: list, unit: Unit | None = None,
          default_scale: str | None = None) -> Free | None:
    """A parameter to fit; its values converted to ``unit`` (None: checked when resolved, SI)."""
    if not isinstance(spec, dict):
        problems.append(Problem(where, "{start: VALUE, bounds: [LOW, HIGH], scale: linear|log}"))
        return None
    problems.extend(unknown_keys(spec, PARAMETER_KEYS, where.source, f"{where.path}."))
    bounds = spec.get("bounds")
    if not isinstance(bounds, list) or len(bounds) != 2 or "start" not in spec:
        problems.append(Problem(where, "needs start: VALUE and bounds: [LOW, HIGH]"))
        return None
    scale = spec.get("scale", default_scale or "linear")
    if scale not in SCALES:
        problems.append(Problem(_at(spec, "scale", where.source, f"{where.path}."), f"{scale!r}: one of linear, log"))
        return None
    also = spec.get("also", [])
    if not isinstance(also, list) or not all(isinstance(a, str) and a.count(".") == 1 for a in also):
        problems.append(Problem(_at(spec, "also", where.source, f"{where.path}."),
                                "also is a list of other INSTANCE.PARAMETER set to the same value"))
        also = []
    free = Free(target, spec["start"], bounds[0], bounds[1], scale == "log", where, "", tuple(also))
    return free if unit is None else checked(free, unit, problems)


def checked(free: Free, unit: Unit, problems: list) -> Free | None:
    """``free`` with its start and bounds (as written) in ``unit``'s SI values, checked: bounds in
    order, the start within them, a log scale's bounds above 0; None with its problems added."""
    values = [_quantity(v, unit, free.where, problems, f"in {unit.name}") for v in (free.start, free.lower, free.upper)]
    if None in values:
        return None
    start, lower, upper = values
    bad = len(problems)
    if not lower < upper:
        problems.append(Problem(free.where, f"bounds [{free.lower}, {free.upper}] are not in increasing order"))
    elif not lower <= start <= upper:
        problems.append(Problem(free.where, f"start {free.start} is outside its bounds [{free.lower}, {free.upper}]"))
    if free.log and lower <= 0:
        problems.append(Problem(free.where, f"a log scale needs bounds above 0, not [{free.lower}, {free.upper}]"))
    if len(problems) > bad:
        return None
    return Free(free.target, start, lower, upper, free.log, free.where, unit.name, free.also)
