"""``orchestrate compare``: several scenarios (open loop, PID, VSS, ...) on one figure, with a
table of response metrics (thesis Figures 72, 74, 75 and 80).

A comparison file names the cases::

    description: Velocity control, open loop vs PID vs VSS (thesis Figure 75)
    variable: cylinder.v       # the response plotted and measured
    current: valve.i           # the valve current (chattering index; default valve.i)
    reference: 0.8267 in/s     # for cases without a controller (default: the controlled cases')
    cases:
      open loop: {scenario: step_response.yaml}
      PID: {scenario: pid_velocity.yaml}
      VSS: {scenario: vss_velocity.yaml, set: {controller.boundary_layer: 0.5 mm/s}}

Scenario paths are relative to the file. A case with a controller is measured against the
reference its controller gets; a case without one (the open loop) against ``reference``, held
from the start. Results: ``compare.csv`` and ``compare.json`` (the metrics of
:func:`orchestrator.analyses.response.metrics` per case), ``compare.png`` (response and current of every
case), and each case's run in ``<case>/`` (results.csv, run.json, plot.png).
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import Location, Problem, ScenarioError
from ..core.output import name_problem
from ..core.reading import line_of, read_yaml, unknown_keys
from ..core.figures import DPI, band, chattering, legend_above, line_style, time_axis
from ..core.results import display, pyplot, write_run
from ..core.schema import Value, value_text
from ..core.strict_json import write_json
from . import INPUT, OUTPUT
from . import control_design as control, response

KEYS = ("description", "variable", "current", "reference", "cases")
CASE_KEYS = ("scenario", "set")
METRICS = ("delay", "rise_time", "overshoot", "settling_time", "steady_error", "steady_ripple", "ise", "chattering",
           "first_peak_time", "first_peak", "oscillation_hz")
METRIC_UNITS = {"delay": "s", "rise_time": "s", "overshoot": "%", "settling_time": "s", "steady_ripple": "%",
                "chattering": "A/s", "first_peak_time": "s", "first_peak": "%", "oscillation_hz": "Hz"}


@dataclass(frozen=True)
class Case:
    label: str
    scenario: Path
    changes: tuple[tuple[str, Value], ...]
    """The case's ``set:``, ``(INSTANCE.PARAM, Value)`` pairs with their lines in the file."""
    where: Location

    @property
    def overrides(self) -> list[str]:
        """The changes as text: ``["controller.boundary_layer=0.5 mm/s"]``."""
        return [f"{target}={value_text(value.raw)}" for target, value in self.changes]


@dataclass(frozen=True)
class Comparison:
    path: Path
    cases: tuple[Case, ...]
    variable: str = OUTPUT
    current: str = INPUT
    reference: object = None
    reference_where: Location | None = None
    description: str = ""


def load(path: Path) -> Comparison:
    """Read a comparison file; raise :class:`ScenarioError` with every problem."""
    source = str(path)
    data, problems, _ = read_yaml(path, "comparison")
    if not isinstance(data, dict):
        raise ScenarioError([Problem(Location(source, 1, ""), "a comparison file is a mapping with 'cases'")])

    def at(mapping, key, prefix=""):
        return Location(source, line_of(mapping, key), prefix + key)

    problems.extend(unknown_keys(data, KEYS, source))
    cases = []
    raw = data.get("cases")
    if not isinstance(raw, dict) or not raw:
        problems.append(Problem(at(data, "cases"), "missing: a mapping of case names to {scenario: FILE, set: {...}}"))
        raw = {}
    for label, spec in raw.items():
        where = at(raw, str(label), "cases.")
        bad_name = name_problem(label if isinstance(label, str) else str(label))
        if bad_name:
            problems.append(Problem(where, f"the case name {str(label)[:80]!r} {bad_name} (it names the case's "
                                           f"folder in the result)"))
            continue
        if not isinstance(spec, dict) or not isinstance(spec.get("scenario"), str):
            problems.append(Problem(where, "each case is {scenario: FILE} with an optional "
                                           "set: {INSTANCE.PARAM: VALUE}"))
            continue
        problems.extend(unknown_keys(spec, CASE_KEYS, source, f"cases.{label}."))
        sets = spec.get("set") or {}
        if not isinstance(sets, dict):
            problems.append(Problem(at(spec, "set", f"cases.{label}."), "a mapping INSTANCE.PARAM: VALUE"))
            sets = {}
        scenario = (path.parent / spec["scenario"]).resolve()
        if not scenario.is_file():
            problems.append(Problem(at(spec, "scenario", f"cases.{label}."), f"no scenario file {spec['scenario']!r} "
                                                                              f"(relative to {path.parent})"))
        changes = tuple((str(k), Value(v, at(sets, k, f"cases.{label}.set."))) for k, v in sets.items())
        cases.append(Case(str(label), scenario, changes, where))
    for key in ("variable", "current"):
        if key in data and not (isinstance(data[key], str) and data[key].count(".") >= 1):
            problems.append(Problem(at(data, key), f"{key} is INSTANCE.VARIABLE, e.g. cylinder.v"))
    if problems:
        raise ScenarioError(problems)
    return Comparison(path, tuple(cases), data.get("variable", OUTPUT), data.get("current", INPUT),
                      data.get("reference"), at(data, "reference") if "reference" in data else None,
                      data.get("description", ""))


def _ref(text: str) -> tuple[str, str]:
    instance, _, name = text.partition(".")
    return instance, name


def run(comparison: Comparison, out: Path, fmu_dir: Path | None = None, backend: str = "fmu",
        say=print) -> list[dict]:
    """Run every case (all are loaded and checked first) and write the comparison into ``out``."""
    from ..core import runner
    from ..core.units import Unit, UnitProblem, to_si

    systems = _systems(comparison, fmu_dir, say)
    loops = {label: control.find_loop(system) if control.controllers(system) else None
             for label, system in systems.items()}
    unit_obj = _unit_of(systems, comparison.variable) or Unit("1")
    unit = unit_obj.name
    fixed_reference = None
    if comparison.reference is not None:
        try:
            fixed_reference = to_si(comparison.reference, unit_obj)
        except UnitProblem as e:
            raise ScenarioError([Problem(comparison.reference_where, str(e))]) from None
    rows, curves = [], {}
    for case in comparison.cases:
        system, loop = systems[case.label], loops[case.label]
        refs = [_ref(comparison.variable), _ref(comparison.current)]
        if loop is not None:
            refs.append(loop.reference)
        system = system.recording(refs)
        prepared, result = runner.simulate(system, backend)
        t = result.time
        y, u = result[comparison.variable], result[comparison.current]
        if loop is not None:
            r = result[".".join(loop.reference)]
        else:
            target = fixed_reference if fixed_reference is not None else _controlled_reference(curves)
            if target is None:
                raise ScenarioError([Problem(case.where, "this case has no controller, so its reference must be given: "
                                                         "add 'reference: VALUE' to the comparison file (or put a "
                                                         "controlled case before it)")])
            r = np.full_like(t, target)
        try:
            figures = response.metrics(t, r, y, u)
        except ValueError as e:
            raise ScenarioError([Problem(case.where, f"{e} ({comparison.variable} against its reference)")]) from None
        rows.append({"case": case.label, "scenario": str(case.scenario), "overrides": list(case.overrides),
                     **{k: _clean(figures.get(k)) for k in METRICS}})
        curves[case.label] = (t, r, y, u, result, prepared)
        say(f"  {case.label}: done ({result.n_steps} steps, {result.wall_time:.2f} s)")
    _write(Path(out), comparison, rows, curves, unit, backend)
    return rows


def _systems(comparison: Comparison, fmu_dir: Path | None, say) -> dict:
    """Every case's system, with its changes; every problem of every case at once."""
    from ..core import runner

    systems, problems = {}, []
    for case in comparison.cases:
        try:
            system = runner.load(case.scenario, (), fmu_dir, say=say).with_parameters(case.changes)
        except ScenarioError as e:
            problems.extend(Problem(p.where, f"(case {case.label!r}) {p.message}") for p in e.problems)
            continue
        for key, text in (("variable", comparison.variable), ("current", comparison.current)):
            i, v = _ref(text)
            if i not in system.instances or v not in system.instances[i].type.variables:
                problems.append(Problem(Location(str(comparison.path), None, key),
                                        f"case {case.label!r}: no variable {text!r} in {case.scenario.name}"))
        systems[case.label] = system
    if problems:
        raise ScenarioError(problems)
    return systems


def _write(work: Path, comparison: Comparison, rows: list[dict], curves: dict, unit: str, backend: str) -> None:
    """Each case's run in its folder, ``compare.csv``, ``compare.json`` and ``compare.png``."""
    work.mkdir(parents=True, exist_ok=True)
    used: set[str] = set()
    for case in comparison.cases:
        *_, result, prepared = curves[case.label]
        folder = _folder(case.label)
        while folder in used:  # two labels that read alike as folder names
            folder += "-"
        used.add(folder)
        write_run(work / folder, prepared, result, backend)
    with open(work / "compare.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case"] + [f"{k} [{METRIC_UNITS.get(k, unit if k == 'steady_error' else f'({unit})^2*s')}]"
                               for k in METRICS])
        for row in rows:
            w.writerow([row["case"]] + ["" if row[k] is None else f"{row[k]:.6g}" for k in METRICS])
    write_json(work / "compare.json", {
        "description": comparison.description, "variable": comparison.variable, "unit": unit,
        "metric_units": {**METRIC_UNITS, "steady_error": unit, "ise": f"({unit})^2*s"},
        "settling_band": response.SETTLING_BAND, "delay_fraction": response.DELAY_FRACTION,
        "steady_fraction": response.STEADY_FRACTION, "cases": rows})
    _plot(work / "compare.png", comparison, curves, rows, unit)


def _unit_of(systems, ref):
    i, v = _ref(ref)
    return next(iter(systems.values())).instances[i].unit(v)


def _controlled_reference(curves) -> float | None:
    return float(next(iter(curves.values()))[1][-1]) if curves else None


def _clean(v):
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v


def _folder(label: str) -> str:
    """The folder name of a case: its label with what is not a letter, digit, ``_``, ``.`` or ``-``
    as ``-``; never hidden, ``.`` or ``..`` (the label was checked by ``name_problem`` already)."""
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", label).strip("-")
    return name if name and not name.startswith(".") else f"case-{name}".rstrip("-")


def _plot(path: Path, comparison: Comparison, curves, rows: list[dict], unit: str) -> None:
    """Write ``compare.png`` (:func:`_figure`; ``rows``, the metrics, are not drawn)."""
    plt = pyplot()
    fig = _figure(comparison, curves, unit)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)


def _figure(comparison: Comparison, curves, unit: str):
    """The response (above) and the current (below) of every case against time.

    Each case has its own colour and dash in both panels. A chattering trace (a VSS current,
    :func:`~orchestrator.core.figures.chattering`) is drawn as its band, minimum to maximum, with
    its mean, beneath the other cases' lines; a trace several cases share is drawn once, labelled
    with them all; each distinct reference once, dashed grey, on top. The caller closes the figure.
    """
    plt = pyplot()
    shown, scale = display(unit)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(10, 7), dpi=DPI, gridspec_kw={"height_ratios": [3, 2]})
    ts, tu = time_axis(max(c[0][-1] - c[0][0] for c in curves.values()))
    _references(axes[0], curves, ts, scale)
    place = {label: k for k, label in enumerate(curves)}
    for ax, which, factor in ((axes[0], 2, scale), (axes[1], 3, 1e3)):
        for labels, t, v in _distinct([(label, c[0], c[which]) for label, c in curves.items()]):
            _trace(ax, t * ts, v * factor, _joined(labels, len(curves)), place[labels[0]])
    axes[0].set_ylabel(f"{comparison.variable} [{shown}]")
    axes[1].set_ylabel(f"{comparison.current} [mA]")
    axes[1].set_xlabel(f"time [{tu}]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(comparison.description or comparison.path.stem, fontsize=10)
    fig.tight_layout()
    legend_above(fig, axes)
    return fig


def _references(ax, curves, ts: float, scale: float) -> None:
    """Each distinct reference once, dashed, above every case."""
    drawn: list[tuple[np.ndarray, np.ndarray]] = []
    for label, (t, r, *_) in curves.items():
        if not any(np.allclose(np.interp(t, td, rd), r, rtol=1e-9, atol=0.0) for td, rd in drawn):
            ax.plot(t * ts, r * scale, "--", color=str(0.2 + 0.25 * min(len(drawn), 2)), linewidth=1,
                    label="reference" if not drawn else f"reference ({label})", zorder=10)
            drawn.append((t, r))


def _distinct(traces: list[tuple[str, np.ndarray, np.ndarray]]) -> list[tuple[list[str], np.ndarray, np.ndarray]]:
    """``(labels, t, v)`` per distinct trace: the cases whose traces are the same, together."""
    groups: list[tuple[list[str], np.ndarray, np.ndarray]] = []
    for label, t, v in traces:
        same = next((g for g in groups if _same(g[1], g[2], t, v)), None)
        if same is None:
            groups.append(([label], t, v))
        else:
            same[0].append(label)
    return groups


def _same(t1: np.ndarray, v1: np.ndarray, t2: np.ndarray, v2: np.ndarray) -> bool:
    """Whether two traces end together (within a step) and agree to 1e-9 at the first one's times
    (the same 5 mA at different steps too)."""
    step = float(np.max(np.diff(t2), initial=0.0))
    tol = 1e-9 * float(np.max(np.abs(v2), initial=0.0))
    return abs(t1[-1] - t2[-1]) <= step and bool(np.allclose(np.interp(t1, t2, v2), v1, rtol=1e-9, atol=tol))


def _joined(labels: list[str], cases: int) -> str:
    if len(labels) == 1:
        return labels[0]
    return "every case (the same)" if len(labels) == cases else f"{', '.join(labels)} (the same)"


def _trace(ax, t: np.ndarray, v: np.ndarray, label: str, k: int) -> None:
    """A case's trace in the ``k``-th style: a line; a chattering trace's band and mean, beneath."""
    style = line_style(k)
    if not chattering(v):
        ax.plot(t, v, label=label, **style)
        return
    low, high, mean, chatters = band(v)
    ax.fill_between(t, low, high, where=chatters, color=style["color"], alpha=0.3, linewidth=0, zorder=1,
                    label=f"{label}: chattering, min to max")
    ax.plot(t, mean, color=style["color"], linewidth=1.0, zorder=2, label=f"{label} (mean where it chatters)")


def table(rows: list[dict], unit: str) -> str:
    """The metrics as a text table, in engineering units."""
    shown, scale = display(unit)
    head = ["case", "delay [ms]", "rise [ms]", "overshoot [%]", "settling [ms]", f"steady error [{shown}]",
            "ripple [%]", "ISE", "chattering [mA/s]", "1st peak [ms]", "1st peak [%]", "oscillation [Hz]"]
    scales = {"delay": 1e3, "rise_time": 1e3, "settling_time": 1e3, "steady_error": scale, "chattering": 1e3,
              "first_peak_time": 1e3}
    lines = [head]
    for row in rows:
        cells = [row["case"]]
        for k in METRICS:
            v = row[k]
            cells.append("-" if v is None else f"{v * scales.get(k, 1.0):.4g}")
        lines.append(cells)
    widths = [max(len(r[j]) for r in lines) for j in range(len(head))]
    return "\n".join("  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths)))
                     for r in lines)
