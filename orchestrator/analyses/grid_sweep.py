"""``orchestrate sweep``: a scenario over a grid of parameters, in parallel on Dask.

    orchestrate sweep SCENARIO --grid line_a.length,line_b.length=10 in,100 in,200 in \\
                               --grid signal.amplitude=5 mA,10 mA,15 mA,20 mA [--workers N | --scheduler ADDRESS]

Each ``--grid`` is one axis: the parameters before ``=`` take each value together; the grid is
every combination of the axes' values. A sweep file (YAML with ``scenario:`` and ``grid:``, see
``scenarios/sweep_lines.yaml``) says the same. Every point runs as ``orchestrate run`` would, into
``OUT/point-NNN/``, on a Dask cluster: a local one with ``N`` worker processes (default: one per
core, as many as the memory holds), or the one at ``ADDRESS`` (whose workers must see this
repository and the scenario at the same paths). ``OUT/sweep.csv`` tabulates the grid in SI with
figures per point: the output's steady value, response delay (to 2 % of it), first-peak time and
overshoot (step-like inputs), the lowest resonance of the pulse or step test (the hydraulic mode)
and its damping, the lumped-mass linear theory's natural frequency and damping at the point's
parameters, and the lowest resonance of the network with laminar four-pole lines (and its
half-power damping). A point that fails is recorded as failed, with its error; the others finish.
``OUT/sweep.png`` plots the figures against the last axis; where the points were pulse or step
tests, ``OUT/sweep_bode.png`` overlays their responses with the laminar network's, as numbers in
``OUT/frequency_responses.csv``.

A sweep file may also say ``set: {INSTANCE.PARAM: VALUE, ...}``, changes of every run, and
``reference: {INSTANCE.PARAM: VALUE, ...}``, one more run beside the grid with these changes (after
``set``), drawn in every figure as the reference (a static spool beside a grid of spool
bandwidths, say); it runs into ``OUT/reference/``, its row in ``sweep.csv`` is ``reference``.

Refused before any system is built: a parameter on two axes (or also in ``--set`` or ``set:``), an
empty value, more than :data:`MAX_POINTS` points; before any point runs: runs that together take
more than ``--max-total-steps`` communication steps (:func:`work_problems`).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml

from ..core.courant import TYPICAL_STEPS_PER_SECOND, estimated_steps
from ..core.errors import Location, Problem, ScenarioError
from ..core.reading import line_of, read_yaml, unknown_keys
from ..core.schema import Value, value_text
from . import INPUT, OUTPUT

SWEEP_KEYS = ("description", "scenario", "set", "reference", "grid", "input", "output")
COLUMNS = ("steady_output", "delay_s", "first_peak_time_s", "overshoot", "identified_frequency_hz", "identified_damping_ratio",
           "linear_natural_frequency_hz", "linear_damping_ratio", "network_peak_frequency_hz",
           "network_damping_ratio", "steps", "wall_time_s")
REFERENCE = "reference"
"""The reference run's folder and its row's name in ``sweep.csv``."""
MAX_POINTS = 1000
"""The most points a grid may have (10 x 10 x 10): each is a folder of results, its system is built
(3-6 ms) and sent to the workers (47 kB pickled) before any runs; more are refused before any is built."""
MAX_TOTAL_STEPS = 100_000_000
"""The most communication steps of all the runs together, unless ``--max-total-steps`` says more:
about 3.5 hours of one core at the master's typical speed (twenty runs at the default max_steps)."""


@dataclass(frozen=True)
class Axis:
    """Parameters that take each of ``values`` together."""

    parameters: tuple[str, ...]
    values: tuple[object, ...]
    where: Location


@dataclass(frozen=True)
class Sweep:
    scenario: Path
    axes: tuple[Axis, ...]
    input: str = INPUT
    output: str = OUTPUT
    description: str = ""
    fixed: tuple[str, ...] = ()
    """``--set`` overrides applied to every point."""
    common: tuple[tuple[str, Value], ...] = ()
    """The sweep file's ``set:``, changes of every run (before the grid's)."""
    reference: tuple[tuple[str, Value], ...] | None = None
    """The sweep file's ``reference:``, the changes of the reference run after ``common``
    (``None``: no reference run)."""
    max_total_steps: float = MAX_TOTAL_STEPS
    """The most communication steps of all the runs together (:func:`work_problems`)."""

    def points(self) -> list[list[str]]:
        """Each point's changes as text, after the ``--set`` ones: ``["line_a.length=10 in", ...]``."""
        return [self.texts(point) for point in self.changes()]

    def changes(self) -> list[tuple[tuple[str, Value], ...]]:
        """Each point's changes of the scenario, ``(INSTANCE.PARAM, Value)`` pairs, in grid order
        (the last axis varies fastest), after the sweep file's ``set:``; each value carries its
        place (``--grid ...`` or the sweep file's line)."""
        return [self._point(combo) for combo in itertools.product(*[axis.values for axis in self.axes])]

    def probes(self) -> list[tuple[tuple[str, Value], ...]]:
        """Changes that try each axis's values once, the other axes at their first values: a
        wrong name or value shows in these as in all the points, at a fraction of the cost."""
        first = [axis.values[0] for axis in self.axes]
        return [self._point(first)] + [self._point(first[:k] + [v] + first[k + 1:])
                                       for k, axis in enumerate(self.axes) for v in axis.values[1:]]

    def _point(self, combo) -> tuple[tuple[str, Value], ...]:
        return self.common + tuple((p, Value(v, axis.where)) for axis, v in zip(self.axes, combo)
                                   for p in axis.parameters)

    def reference_changes(self) -> tuple[tuple[str, Value], ...] | None:
        """The reference run's changes (``set:``, then ``reference:``), or ``None``."""
        return None if self.reference is None else self.common + self.reference

    def texts(self, point) -> list[str]:
        """The changes ``point`` (one of :meth:`changes`) as text, after the ``--set`` ones."""
        return [str(o) for o in self.fixed] + [f"{p}={value_text(v.raw)}" for p, v in point]

    @property
    def parameters(self) -> list[str]:
        """The grid's parameters, ``INSTANCE.PARAM``, axis by axis."""
        return [p for axis in self.axes for p in axis.parameters]

    @property
    def count(self) -> int:
        """The number of points (without the reference)."""
        return math.prod(len(axis.values) for axis in self.axes)

    @property
    def targets(self) -> list[str]:
        """Every ``INSTANCE.PARAM`` a run changes: ``--set``, ``set:``, ``reference:``, then the grid's."""
        given = [o.split("=", 1)[0].strip() for o in self.fixed] + [p for p, _ in self.common + (self.reference or ())]
        return list(dict.fromkeys([p for p in given if _is_parameter(p)] + self.parameters))

    def where(self) -> Location:
        """The grid's place: ``--grid A --grid B``, or the sweep file's ``grid`` key."""
        if all(axis.where.source == "--grid" for axis in self.axes):
            return Location("--grid", None, " --grid ".join(axis.where.path for axis in self.axes))
        return Location(self.axes[0].where.source, self.axes[0].where.line, "grid")

    def describe(self) -> str:
        """``line_a.length,line_b.length (3 values) x signal.amplitude (4 values) = 12 points``."""
        return " x ".join(f"{','.join(a.parameters)} ({len(a.values)} value{'s' if len(a.values) != 1 else ''})"
                          for a in self.axes) + f" = {self.count} point{'s' if self.count != 1 else ''}"


def parse_grid(texts: list[str]) -> tuple[Axis, ...]:
    """``--grid`` options into axes; every malformed one reported at once (an empty value too:
    ``5 mA,,10 mA`` or a trailing comma)."""
    axes, problems = [], []
    for text in texts:
        where = Location("--grid", None, text)
        names, sep, values = text.partition("=")
        parameters = tuple(n.strip() for n in names.split(","))
        items = tuple(v.strip() for v in values.split(","))
        if not sep or not values.strip() or not all(_is_parameter(p) for p in parameters):
            problems.append(Problem(where, "expected INSTANCE.PARAM[,INSTANCE.PARAM...]=V1,V2,..., e.g. "
                                           "line_a.length,line_b.length=10 in,100 in"))
        elif not all(items):
            empty = ", ".join(str(k + 1) for k, v in enumerate(items) if not v)
            problems.append(Problem(where, f"value {empty} of {len(items)} is empty: every value between commas "
                                           f"must be given (a trailing comma leaves an empty one)"))
        else:
            axes.append(Axis(parameters, tuple(yaml.safe_load(v) if _number(v) else v for v in items), where))
    if problems:
        raise ScenarioError(problems)
    return tuple(axes)


def _is_parameter(name: str) -> bool:
    """Whether ``name`` has the form INSTANCE.PARAM."""
    instance, dot, parameter = name.partition(".")
    return bool(dot and instance.strip() and parameter.strip() and "." not in parameter)


def _number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def load_sweep_file(path: Path) -> Sweep:
    """A sweep file: ``scenario`` (relative to the file), ``grid`` (a list of one-key mappings
    ``"a.p,b.q": [values]``), optional ``input``, ``output``, ``description``."""
    source = str(path)
    data, problems, _ = read_yaml(path, "sweep")

    def at(key):
        return Location(source, line_of(data, key), key)

    if not isinstance(data, dict):
        raise ScenarioError([Problem(Location(source, 1, ""), "a sweep file is a mapping with 'scenario' and 'grid'")])
    problems.extend(unknown_keys(data, SWEEP_KEYS, source))
    scenario = data.get("scenario")
    if not isinstance(scenario, str):
        problems.append(Problem(at("scenario"), "missing: the sweep must name its scenario file"))
    grid = data.get("grid")
    axes = []
    if not isinstance(grid, list) or not grid:
        problems.append(Problem(at("grid"), "missing: a list of axes, e.g. '- line_a.length: [10 in, 100 in]'"))
    else:
        for i, item in enumerate(grid):
            where = Location(source, line_of(grid, i), f"grid[{i}]")
            if not isinstance(item, dict) or len(item) != 1:
                problems.append(Problem(where, "each axis is one mapping 'a.p[,b.q]: [values]'"))
                continue
            (names, values), = item.items()
            parameters = tuple(n.strip() for n in str(names).split(","))
            if not isinstance(values, list) or not values or not all(_is_parameter(p) for p in parameters):
                problems.append(Problem(where, "each axis is one mapping 'a.p[,b.q]: [values]'"))
            elif empty := [k + 1 for k, v in enumerate(values) if v is None or (isinstance(v, str) and not v.strip())
                           or isinstance(v, (list, dict))]:
                problems.append(Problem(where, f"value {', '.join(map(str, empty))} of {len(values)} is empty or not "
                                               f"a single value: each is a number or a quantity such as '10 in'"))
            else:
                axes.append(Axis(parameters, tuple(values), where))
    common, reference = (_changes(data, key, source, problems) for key in ("set", "reference"))
    if problems:
        raise ScenarioError(problems)
    return Sweep((path.parent / scenario).resolve(), tuple(axes), data.get("input", INPUT),
                 data.get("output", OUTPUT), data.get("description", ""), common=common or (),
                 reference=reference)


def _changes(data: dict, key: str, source: str, problems: list) -> tuple[tuple[str, Value], ...] | None:
    """A sweep file's ``set:`` or ``reference:`` mapping as changes (``None`` if absent)."""
    if key not in data:
        return None
    mapping = data[key]
    if not isinstance(mapping, dict) or not mapping or not all(str(k).count(".") == 1 for k in mapping):
        problems.append(Problem(Location(source, line_of(data, key), key),
                                "a mapping INSTANCE.PARAM: VALUE, e.g. {valve.spool_dynamics: static}"))
        return None
    return tuple((str(k), Value(v, Location(source, line_of(mapping, k), f"{key}.{k}"))) for k, v in mapping.items())


def sweep_problems(sweep: Sweep) -> list[Problem]:
    """What is wrong with the grid itself, before any system is built: a value twice on an axis; a
    parameter on two axes, twice on one, or also in ``--set`` or ``set:`` (one value would silently
    win); more than :data:`MAX_POINTS` points."""
    problems, seen = [], {}
    given = {o.split("=", 1)[0].strip(): Location("--set", None, str(o)) for o in sweep.fixed}
    given.update((p, v.where) for p, v in sweep.common)
    for axis in sweep.axes:
        texts = [value_text(v) for v in axis.values]
        if repeated := [str(k + 1) for k, v in enumerate(texts) if v in texts[:k]]:
            problems.append(Problem(axis.where, f"value {', '.join(repeated)} repeats an earlier one; each value once"))
        for k, p in enumerate(axis.parameters):
            if p in axis.parameters[:k]:
                problems.append(Problem(axis.where, f"names {p} twice; each parameter once"))
            elif p in seen:
                problems.append(Problem(axis.where, f"{p} is also swept by {seen[p]}; a parameter takes one axis "
                                                    f"(parameters that vary together go before '=' of one axis)"))
            elif p in given:
                problems.append(Problem(axis.where, f"{p} is also set by {given[p]}, which the grid would silently "
                                                    f"override; drop one"))
            seen.setdefault(p, axis.where)
    if sweep.count > MAX_POINTS:
        problems.append(Problem(sweep.where(), f"the grid {sweep.describe()}, more than the {MAX_POINTS} a sweep "
                                               f"may have; sweep fewer values, or split it into several sweeps"))
    return problems


def check(sweep: Sweep, fmu_dir: Path | None, say: Callable[[str], None]):
    """Check the grid (:func:`sweep_problems`), try each axis value once, estimate the work
    (:func:`work_problems`), then make every point's system before running any, so that a wrong
    name, unit or grid stops the sweep at once (a value the FMU itself rejects fails only its
    point, when it runs).

    Returns
    -------
    systems : list of System
        Each point's system, in the order of :meth:`Sweep.points`, then the reference's (if any).
    units : dict of str to str
        The SI unit of each parameter a run changes (:attr:`Sweep.targets`), of the input and of the output.
    """
    from ..core import runner

    _refuse_if_any(sweep_problems(sweep))
    base = runner.load(sweep.scenario, list(sweep.fixed), fmu_dir, say=say)  # builds the FMUs once
    reference = sweep.reference_changes()
    extra = [reference] if reference is not None else []
    probes, problems = _systems(base, sweep.probes() + extra)
    _refuse_if_any(problems + _variable_problems(sweep, probes[0] if probes else None))
    steps = {estimated_steps(system) for system in probes}
    if len(steps) == 1:  # no axis alone changes the step: an early estimate, before the rest is built
        _refuse_if_any(work_problems(sweep, steps.pop() * (sweep.count + len(extra))))
    systems, problems = _systems(base, sweep.changes() + extra)
    _refuse_if_any(problems)  # two axes together may still change it (both lines longer): every point's
    _refuse_if_any(work_problems(sweep, sum(estimated_steps(system) for system in systems)))
    first = systems[0]
    units = {ref: first.instances[ref.partition(".")[0]].unit_of(ref.partition(".")[2])
             for ref in sweep.targets + [sweep.input, sweep.output] if _variable_of(first, ref)}
    return systems, units


def _refuse_if_any(problems: list[Problem]) -> None:
    if problems:
        raise ScenarioError(list(dict.fromkeys(problems)))


def _systems(base, changes: list) -> tuple[list, list[Problem]]:
    """``base`` with each of ``changes``, and every problem of those that fail."""
    systems, problems = [], []
    for point in changes:
        try:
            systems.append(base.with_parameters(point))
        except ScenarioError as e:
            problems.extend(e.problems)
    return systems, problems


def _variable_of(system, ref: str, parameter: bool = False) -> bool:
    """Whether ``ref`` (INSTANCE.NAME) names a variable (a parameter) of ``system``."""
    instance, _, name = ref.partition(".")
    inst = system.instances.get(instance)
    return inst is not None and name in (inst.parameters if parameter else inst.type.variables)


def _variable_problems(sweep: Sweep, system) -> list[Problem]:
    """``--input`` or ``--output`` naming no variable of the system."""
    return [Problem(Location(option, None, ref), f"no variable {ref!r} in the scenario")
            for option, ref in (("--input", sweep.input), ("--output", sweep.output))
            if system is not None and not _variable_of(system, ref)]


def work_problems(sweep: Sweep, total: float) -> list[Problem]:
    """``total`` steps of all the runs beyond :attr:`Sweep.max_total_steps`, as the master refuses a
    run beyond ``max_steps``: the grid, the count, the time it would take and how to ask for it."""
    if total <= sweep.max_total_steps:
        return []
    hours = total / TYPICAL_STEPS_PER_SECOND / 3600
    ask = f"{math.ceil(total * 1.001):.3g}"
    runs = sweep.count + (sweep.reference is not None)
    return [Problem(sweep.where(), f"the grid {sweep.describe()}{' and the reference' if runs > sweep.count else ''}"
                                   f" take about {total:.3g} communication steps in all ({total / runs:.3g} a run), "
                                   f"more than --max-total-steps {sweep.max_total_steps:.3g} (roughly {hours:.3g} h "
                                   f"of one core at {TYPICAL_STEPS_PER_SECOND} steps/s); sweep fewer points or "
                                   f"shorter runs, or run it on purpose with --max-total-steps {ask}")]


def run_sweep(sweep: Sweep, out: Path, workers: int | None = None, scheduler: str | None = None,
              fmu_dir: Path | None = None, progress: Callable[[float], None] | None = None,
              say: Callable[[str], None] = print) -> list[dict]:
    """Run every point (and the reference) on Dask into the folder ``out`` (``OUT/point-NNN``,
    ``OUT/reference``), write ``sweep.csv``, ``sweep.json``, ``sweep.png`` and, for pulse or step
    tests, ``sweep_bode.png`` and ``frequency_responses.csv``; return the point records (each with
    its ``values`` in SI and its folder ``out`` relative to ``out``). ``progress(done, total)``
    gets the runs done. A local cluster has no more workers than runs."""
    from ..core.output import name_problem
    from ..core.parallel import dask_client, local_worker_limit
    from .sweep_figures import write_results

    systems, units = check(sweep, fmu_dir, say)
    points = sweep.points()
    folders = [f"point-{k:03d}" for k in range(len(points))] + ([REFERENCE] if sweep.reference is not None else [])
    if sweep.reference is not None:
        points.append(sweep.texts(sweep.reference_changes()))
    bad = [f"{name!r} {why}" for name in folders if (why := name_problem(name))]
    if bad:
        raise ValueError(f"a sweep's folder name {bad[0]}")  # the names are this module's own
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    runs = f"{len(points) - (sweep.reference is not None)} points" + (" and the reference" if sweep.reference else "")
    if not scheduler:
        workers = min(workers or local_worker_limit()[0], len(systems))
        say(f"sweep: {runs}: starting {workers} local Dask worker{'s' if workers != 1 else ''}")
    with dask_client(workers, scheduler) as client:
        if scheduler:
            say(f"sweep: {runs} on the {len(client.scheduler_info()['workers'])} workers at {scheduler}")
        records = _run_points(client, systems, points, [out / name for name in folders], sweep, progress)
    for record, name, system in zip(records, folders, systems):
        record.update(out=name, values={ref: system.instances[ref.split(".")[0]].parameters[ref.split(".")[1]]
                                        for ref in sweep.targets if _variable_of(system, ref, True)})
    reference = records.pop() if sweep.reference is not None else None
    write_results(out, sweep, records, reference, units, COLUMNS)
    return records + ([reference] if reference is not None else [])


def _run_points(client, systems: list, points: list[list[str]], folders: list[Path], sweep: Sweep,
                progress: Callable[[float], None] | None) -> list[dict]:
    """Each system run on ``client`` into its folder, its record; a worker that dies fails its point."""
    from dask.distributed import as_completed

    from .sweep_point import run_point

    futures = {client.submit(run_point, system, points[k], str(folders[k]), sweep.input, sweep.output, pure=False,
                             key=f"servo-point-{k}-{time.time_ns()}"): k for k, system in enumerate(systems)}
    records: list[dict] = [{}] * len(points)
    for done, future in enumerate(as_completed(futures), start=1):
        k = futures[future]
        try:
            records[k] = future.result()
        except Exception as e:  # noqa: BLE001 - the worker itself died: the point failed
            records[k] = {"overrides": points[k], "status": "failed", "error": f"worker failed: {e!r}"}
        if progress is not None:
            progress(done, len(points))
    return records
