"""``orchestrate sweep``: a scenario over a grid of parameters, in parallel on Dask.

    orchestrate sweep SCENARIO --grid line_a.length,line_b.length=10 in,100 in,200 in \\
                               --grid signal.amplitude=5 mA,10 mA,15 mA,20 mA [--workers N | --scheduler ADDRESS]

Each ``--grid`` is one axis: the parameters before ``=`` take each value together; the grid is
every combination of the axes' values. A sweep file (YAML with ``scenario:`` and ``grid:``, see
``scenarios/sweep_lines.yaml``) says the same. Every point runs as ``orchestrate run`` would, into
``OUT/point-NNN/``, on a Dask cluster: a local one with ``N`` worker processes (default: one per
core), or the one at ``ADDRESS`` (whose workers must see this repository and the scenario at the
same paths). ``OUT/sweep.csv`` tabulates the grid with figures per point: the output's steady
value, response delay (to 2 % of it), first-peak time and overshoot (step-like inputs), the
lowest resonance of the pulse or step test (the hydraulic mode) and its damping, the
lumped-mass linear theory's natural frequency and damping at the point's parameters, and the
resonance of the network with laminar four-pole lines. A point that fails is recorded as
failed, with its error; the others finish. ``OUT/sweep.png`` plots the figures against the last axis.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ..core.errors import Location, Problem, ScenarioError
from ..core.reading import line_of, read_yaml, unknown_keys
from ..core.schema import Value, value_text
from . import INPUT, OUTPUT

SWEEP_KEYS = ("description", "scenario", "grid", "input", "output")
COLUMNS = ("steady_output", "delay_s", "first_peak_time_s", "overshoot", "identified_frequency_hz", "identified_damping_ratio",
           "linear_natural_frequency_hz", "linear_damping_ratio", "network_peak_frequency_hz", "steps", "wall_time_s")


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

    def points(self) -> list[list[str]]:
        """Each point's changes as text, after the ``--set`` ones: ``["line_a.length=10 in", ...]``."""
        return [self.texts(point) for point in self.changes()]

    def changes(self) -> list[tuple[tuple[str, Value], ...]]:
        """Each point's changes of the scenario, ``(INSTANCE.PARAM, Value)`` pairs, in grid order
        (the last axis varies fastest); each value carries its axis's place (``--grid ...`` or the
        sweep file's line)."""
        combos = itertools.product(*[axis.values for axis in self.axes])
        return [tuple((p, Value(v, axis.where)) for axis, v in zip(self.axes, combo) for p in axis.parameters)
                for combo in combos]

    def texts(self, point) -> list[str]:
        """The changes ``point`` (one of :meth:`changes`) as text, after the ``--set`` ones."""
        return [str(o) for o in self.fixed] + [f"{p}={value_text(v.raw)}" for p, v in point]

    @property
    def parameters(self) -> list[str]:
        return [p for axis in self.axes for p in axis.parameters]


def parse_grid(texts: list[str]) -> tuple[Axis, ...]:
    """``--grid`` options into axes; every malformed one reported at once."""
    axes, problems = [], []
    for text in texts:
        where = Location("--grid", None, text)
        names, sep, values = text.partition("=")
        parameters = tuple(n.strip() for n in names.split(",") if n.strip())
        items = tuple(v.strip() for v in values.split(",") if v.strip())
        if not sep or not parameters or not items or not all(p.count(".") == 1 for p in parameters):
            problems.append(Problem(where, "expected INSTANCE.PARAM[,INSTANCE.PARAM...]=V1,V2,..., e.g. "
                                           "line_a.length,line_b.length=10 in,100 in"))
            continue
        axes.append(Axis(parameters, tuple(yaml.safe_load(v) if _number(v) else v for v in items), where))
    if problems:
        raise ScenarioError(problems)
    return tuple(axes)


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
            parameters = tuple(n.strip() for n in str(names).split(",") if n.strip())
            if not isinstance(values, list) or not values or not all(p.count(".") == 1 for p in parameters):
                problems.append(Problem(where, "each axis is one mapping 'a.p[,b.q]: [values]'"))
                continue
            axes.append(Axis(parameters, tuple(values), where))
    if problems:
        raise ScenarioError(problems)
    return Sweep((path.parent / scenario).resolve(), tuple(axes), data.get("input", INPUT),
                 data.get("output", OUTPUT), data.get("description", ""))


def check(sweep: Sweep, fmu_dir: Path | None, say: Callable[[str], None]):
    """Make every point's system before running any, so that a wrong name or unit stops the sweep
    at once (a value the FMU itself rejects fails only its point, when it runs).

    Returns
    -------
    systems : list of System
        Each point's system, in the order of :meth:`Sweep.points`.
    units : dict of str to str
        The SI unit of each grid parameter and of the output.
    """
    from ..core import runner

    base = runner.load(sweep.scenario, list(sweep.fixed), fmu_dir, say=say)  # builds the FMUs once
    problems: list[Problem] = []
    units: dict[str, str] = {}
    systems = []
    for point in sweep.changes():
        try:
            system = base.with_parameters(point)
        except ScenarioError as e:
            problems.extend(p for p in e.problems if p not in problems)
            continue
        systems.append(system)
        for ref in sweep.parameters + [sweep.output]:
            instance, _, name = ref.partition(".")
            if instance in system.instances and name in system.instances[instance].type.variables:
                units[ref] = system.instances[instance].unit_of(name)
            elif ref == sweep.output:
                problems.append(Problem(Location("--output", None, ref), f"no variable {ref!r} in the scenario"))
    if problems:
        raise ScenarioError(list(dict.fromkeys(problems)))
    return systems, units


def run_point(system, texts: list[str], out: str, input_ref: str, output_ref: str) -> dict:
    """Run one point's ``system`` (its changes ``texts``) into ``out`` and summarise it; never
    raises (a failure is a result)."""
    from ..core import runner
    from ..core.output import subfolder
    from ..core.results import write_run

    started = time.perf_counter()
    record = {"overrides": list(texts), "out": out, "status": "ok", "error": ""}
    try:
        system = system.recording([tuple(r.split(".", 1)) for r in (input_ref, output_ref)])
        prepared, result = runner.simulate(system, "fmu")
        with subfolder(Path(out)) as folder:
            write_run(folder, prepared, result, "fmu")
        targets = [o.split("=", 1)[0].strip().split(".", 1) for o in texts]  # INSTANCE.PARAM, not KEY
        record["values"] = {f"{t[0]}.{t[1]}": system.instances[t[0]].parameters[t[1]] for t in targets
                            if len(t) == 2 and t[0] in system.instances and t[1] in system.instances[t[0]].parameters}
        record.update(summarise(system, result, input_ref, output_ref))
        record["steps"] = result.n_steps
    except Exception as e:  # noqa: BLE001 - a failed point is recorded, the sweep goes on
        record["status"] = "failed"
        record["error"] = " | ".join(str(e).splitlines())
    record["wall_time_s"] = round(time.perf_counter() - started, 3)
    return record


def summarise(system, result, input_ref: str, output_ref: str) -> dict:
    """Figures of one run: steady value, first peak and overshoot for a step-like input; the
    strongest pulse-test resonance for a pulse; the linear theory's figures at the point."""
    from . import system_identification as identification
    from .linear_models import NotAServoSystem, servo_parts

    t, u, y = result.time, result[input_ref], result[output_ref]
    figures = {}
    peak_u = float(np.max(np.abs(u)))
    if peak_u == 0 or not np.any(y):
        return figures
    resonances = identification.pulse_test(t, u, y).resonances()  # a step input is a step test
    if resonances:  # the lowest is the hydraulic mode; the lines' own modes lie above it
        first = min(resonances, key=lambda r: r.frequency_hz)
        figures["identified_frequency_hz"] = first.frequency_hz
        figures["identified_damping_ratio"] = first.damping_ratio
    if abs(u[-1]) > 1e-6 * peak_u:  # a step-like input: its steady output and first peak
        tail = y[-max(1, len(y) // 20):]
        steady = float(np.mean(tail))
        figures["steady_output"] = steady
        if steady != 0:
            from .response import DELAY_FRACTION

            z = y * math.copysign(1.0, steady)
            moved = np.nonzero(z >= DELAY_FRACTION * abs(steady))[0]
            if len(moved):
                figures["delay_s"] = float(t[moved[0]] - t[0])
            peaks = np.nonzero((z[1:-1] >= z[:-2]) & (z[1:-1] > z[2:]) & (z[1:-1] > 0.5 * abs(steady)))[0]
            if len(peaks):
                k = peaks[0] + 1
                figures["first_peak_time_s"] = float(t[k])
                figures["overshoot"] = float(z[k] / abs(steady) - 1)
    try:
        parts = servo_parts(system)
        lumped = parts.lumped_mass(peak_u)
    except (NotAServoSystem, ValueError):
        return figures
    figures["linear_natural_frequency_hz"] = lumped.natural_frequency_hz
    figures["linear_damping_ratio"] = lumped.damping_ratio
    f = np.linspace(1.0, 3 * lumped.natural_frequency_hz, 3000)
    figures["network_peak_frequency_hz"] = float(f[np.argmax(np.abs(parts.network(peak_u, f, "laminar")))])
    return figures


def run_sweep(sweep: Sweep, out: Path, workers: int | None = None, scheduler: str | None = None,
              fmu_dir: Path | None = None, progress: Callable[[float], None] | None = None,
              say: Callable[[str], None] = print) -> list[dict]:
    """Run every point on Dask into the folder ``out`` (``OUT/point-NNN``), write ``sweep.csv``,
    ``sweep.json`` and ``sweep.png``; return the point records. ``progress(done, total)`` gets the
    points done."""
    from dask.distributed import as_completed

    from ..core.parallel import dask_client

    systems, units = check(sweep, fmu_dir, say)
    points = sweep.points()
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    with dask_client(workers, scheduler) as client:
        say(f"sweep: {len(points)} points on {len(client.scheduler_info()['workers'])} workers "
            f"({'cluster at ' + scheduler if scheduler else 'local'})")
        futures = {client.submit(run_point, system, points[k], str(out / f"point-{k:03d}"), sweep.input,
                                 sweep.output, pure=False, key=f"servo-point-{k}-{time.time_ns()}"): k
                   for k, system in enumerate(systems)}
        records: list[dict | None] = [None] * len(points)
        for done, future in enumerate(as_completed(futures), start=1):
            k = futures[future]
            try:
                records[k] = future.result()
            except Exception as e:  # noqa: BLE001 - the worker itself died: the point failed
                records[k] = {"overrides": points[k], "out": str(out / f"point-{k:03d}"), "status": "failed",
                              "error": f"worker failed: {e!r}"}
            if progress is not None:
                progress(done, len(points))
    write_table(out / "sweep.csv", sweep, records)
    (out / "sweep.json").write_text(json.dumps({"scenario": str(sweep.scenario), "description": sweep.description,
                                                "input": sweep.input, "output": sweep.output,
                                                "axes": [list(a.parameters) for a in sweep.axes],
                                                "units": units, "points": records}, indent=2, default=float) + "\n")
    plot_sweep(out / "sweep.png", sweep, records, units)
    return records


def write_table(path: Path, sweep: Sweep, records: list[dict]) -> None:
    """``sweep.csv``: one row per point; grid values and figures in SI."""
    parameters = sweep.parameters
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["point", "status"] + parameters + list(COLUMNS) + ["error"])
        for k, r in enumerate(records):
            given = dict(o.split("=", 1) for o in r["overrides"])
            values = r.get("values", {})
            cells = [values.get(p, given[p]) for p in parameters]
            figures = [r.get(c, "") for c in COLUMNS]
            writer.writerow([k, r["status"]] + [_cell(v) for v in cells + figures] + [r["error"]])


def _cell(value) -> str:
    if value is None or value == "":
        return ""
    return f"{value:.10g}" if isinstance(value, float) else str(value)


def _axis_name(axis: Axis) -> str:
    """``length`` for ``line_a.length, line_b.length`` (one parameter of several instances)."""
    names = {p.partition(".")[2] for p in axis.parameters}
    return names.pop() if len(names) == 1 and len(axis.parameters) > 1 else ", ".join(axis.parameters)


def plot_sweep(path: Path, sweep: Sweep, records: list[dict], units: dict[str, str]) -> None:
    """The summary figures against the last axis, one curve per combination of the others
    (Figures 16-17 for a length x current grid): linear theory solid, co-simulation markers."""
    from ..core.results import LEGEND_OUTSIDE, display, pyplot

    plt = pyplot()
    last = sweep.axes[-1]
    key = last.parameters[0]
    groups: dict[str, list[dict]] = {}
    for r in records:
        if r["status"] != "ok":
            continue
        given = dict(o.split("=", 1) for o in r["overrides"])
        label = "; ".join(f"{_axis_name(axis)} = {given[axis.parameters[0]]}" for axis in sweep.axes[:-1])
        groups.setdefault(label, []).append(r)
    x_unit, x_scale = display(units.get(key, ""))
    y_unit, y_scale = display(units.get(sweep.output, ""))
    scale = {"steady_output": y_scale, "first_peak_time_s": 1e3, "delay_s": 1e3}
    panels = []
    if any("identified_frequency_hz" in r for r in records):
        panels += [("natural frequency [Hz]", "linear_natural_frequency_hz", "identified_frequency_hz"),
                   ("damping ratio [-]", "linear_damping_ratio", "identified_damping_ratio")]
    if any("steady_output" in r for r in records):
        panels += [(f"steady {sweep.output} [{y_unit}]", None, "steady_output"), ("overshoot [-]", None, "overshoot"),
                   ("first peak [ms]", None, "first_peak_time_s"), ("response delay [ms]", None, "delay_s")]
    if not panels:
        panels = [("natural frequency [Hz]", "linear_natural_frequency_hz", "identified_frequency_hz")]
    pulse = not any("steady_output" in r for r in records)
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(12, 3 * len(panels) + 0.6), squeeze=False)
    for ax, (label, theory, measured) in zip(axes[:, 0], panels):
        for (group, rows), color in zip(groups.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"] * 10):
            rows = sorted(rows, key=lambda r: r["values"][key])
            x = [r["values"][key] * x_scale for r in rows]
            name = group or "all points"
            if theory:
                ax.plot(x, [r.get(theory, np.nan) for r in rows], "-", color=color,
                        label=f"{name}: linear theory, lumped-mass lines")
            if theory == "linear_natural_frequency_hz":
                ax.plot(x, [r.get("network_peak_frequency_hz", np.nan) for r in rows], ":", color=color,
                        label=f"{name}: linear theory, laminar four-pole lines")
            values = [r.get(measured) for r in rows]
            ax.plot(x, [np.nan if v is None else v * scale.get(measured, 1.0) for v in values], "o--", color=color,
                    label=f"{name}: co-simulation" + (" (pulse test)" if pulse else " (step test)"))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(**{**LEGEND_OUTSIDE, "fontsize": 7})
    axes[-1, 0].set_xlabel(f"{_axis_name(last)} [{x_unit}]" if x_unit else _axis_name(last))
    fig.suptitle(sweep.description or f"sweep of {sweep.scenario.name}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
