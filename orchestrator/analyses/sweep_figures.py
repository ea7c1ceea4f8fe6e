"""The tables and plots of ``orchestrate sweep`` (:mod:`orchestrator.analyses.grid_sweep`; one
point's run and figures: :mod:`orchestrator.analyses.sweep_point`).

- ``sweep.csv``: a row per point (then the reference's): the grid's values in SI whatever unit the
  grid was written in, each unit in its header (``line_a.length [m]``), then the figures in SI
  (``steady_output`` in the output's unit, as ``sweep.json``'s ``units`` say); empty where absent;
- ``sweep.json``: the same, each change's SI value and unit; only finite numbers (else ``null``);
- ``sweep.png``: the figures against the last axis, a colour per combination of the other axes
  (Figures 16-17 for a length x current grid): co-simulation as hollow markers on a thin line,
  over the lumped-mass theory (dashed) and the laminar network (dotted); the reference run (if
  any) as horizontal black lines; the colours' and the styles' legends beside the panels;
- ``sweep_bode.png``: each point's pulse-test (or step-test) frequency response in its trusted
  band, solid, over the linearised network with laminar four-pole lines (spool included),
  dashed, in the same colour; a column per combination of the other axes (up to four), a colour
  per value of the last; the reference in black;
- ``frequency_responses.csv``: the same curves as numbers, one row per point and frequency.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..core.schema import value_text
from ..core.strict_json import write_json

RESPONSE_COLUMNS = ("frequency_hz", "magnitude_db", "phase_deg", "network_magnitude_db", "network_phase_deg")
"""The columns of a point's curves (``record["curves"]``), after ``point``, in ``frequency_responses.csv``."""


def axis_name(axis) -> str:
    """``length`` for ``line_a.length, line_b.length`` (one parameter of several instances)."""
    names = {p.partition(".")[2] for p in axis.parameters}
    return names.pop() if len(names) == 1 and len(axis.parameters) > 1 else ", ".join(axis.parameters)


def _given(record: dict) -> dict:
    return dict(o.split("=", 1) for o in record["overrides"])


def _label(sweep, record: dict, axes) -> str:
    given = _given(record)
    return "; ".join(f"{axis_name(axis)} = {given[axis.parameters[0]]}" for axis in axes)


def reference_label(sweep) -> str:
    """``reference (valve.spool_dynamics = static)``."""
    return "reference (" + ", ".join(f"{p} = {value_text(v.raw)}" for p, v in sweep.reference) + ")"


def plot_sweep(path: Path, sweep, records: list[dict], units: dict[str, str], reference: dict | None = None) -> None:
    """``sweep.png`` (module docstring)."""
    from ..core.results import display, pyplot

    plt = pyplot()
    last = sweep.axes[-1]
    key = last.parameters[0]
    groups: dict[str, list[dict]] = {}
    for r in records:
        if r["status"] == "ok":
            groups.setdefault(_label(sweep, r, sweep.axes[:-1]), []).append(r)
    x_unit, x_scale = display(units.get(key, ""))
    y_unit, y_scale = display(units.get(sweep.output, ""))
    scale = {"steady_output": y_scale, "first_peak_time_s": 1e3, "delay_s": 1e3}
    panels, test = _panels(sweep, records, y_unit)
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(11, 3 * len(panels) + 0.6), squeeze=False)
    numbers = all(type(r["values"].get(key)) in (int, float) for r in records)
    categories = None if numbers else [value_text(v) for v in last.values]
    colors = _colors(plt, len(groups))
    for ax, (label, theory, measured) in zip(axes[:, 0], panels):
        for rows, color in zip(groups.values(), colors):
            if categories is None:
                rows = sorted(rows, key=lambda r: r["values"][key])
            x = [categories.index(_given(r)[key]) if categories else r["values"][key] * x_scale for r in rows]
            if theory:
                ax.plot(x, [r.get(theory, np.nan) for r in rows], "--", color=color, linewidth=1.2, zorder=1)
                ax.plot(x, [r.get(NETWORK[theory], np.nan) for r in rows], ":", color=color, linewidth=2.2, zorder=2)
            ax.plot(x, [np.nan if r.get(measured) is None else r[measured] * scale.get(measured, 1.0) for r in rows],
                    "o-", color=color, linewidth=0.9, markersize=7, markerfacecolor="none", markeredgewidth=1.6,
                    zorder=3)
        if reference is not None and reference["status"] == "ok":
            _reference_lines(ax, reference, theory and NETWORK[theory], measured, scale.get(measured, 1.0))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    if categories:
        axes[-1, 0].set_xticks(range(len(categories)), [str(c) for c in categories])
    axes[-1, 0].set_xlabel(f"{axis_name(last)} [{x_unit or '-'}]" if categories is None else axis_name(last))
    _sweep_legends(axes[0, 0], axes[-1, 0], groups, colors, sweep, test, reference, any(p[1] for p in panels))
    fig.suptitle(sweep.description or f"sweep of {sweep.scenario.name}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


NETWORK = {"linear_natural_frequency_hz": "network_peak_frequency_hz", "linear_damping_ratio": "network_damping_ratio"}
"""The laminar network's figure beside each lumped-mass one."""


def _panels(sweep, records: list[dict], y_unit: str) -> tuple[list[tuple], str]:
    """``sweep.png``'s panels (label, theory column, co-simulation column) and the test's name."""
    panels = []
    if any("identified_frequency_hz" in r for r in records):
        panels += [("natural frequency [Hz]", "linear_natural_frequency_hz", "identified_frequency_hz"),
                   ("damping ratio [-]", "linear_damping_ratio", "identified_damping_ratio")]
    if any("steady_output" in r for r in records):
        panels += [(f"steady {sweep.output} [{y_unit or '-'}]", None, "steady_output"),
                   ("overshoot [-]", None, "overshoot"), ("first peak [ms]", None, "first_peak_time_s"),
                   ("response delay [ms]", None, "delay_s")]
    test = "(step test)" if any("steady_output" in r for r in records) else "(pulse test)"
    return panels or [("natural frequency [Hz]", "linear_natural_frequency_hz", "identified_frequency_hz")], test


def _colors(plt, n: int) -> list:
    """``n`` distinct colours: the default cycle, or a colour map's where it has too few."""
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return cycle[:n] if n <= len(cycle) else [plt.get_cmap("turbo")(k / max(1, n - 1)) for k in range(n)]


def _sweep_legends(top, bottom, groups: dict, colors: list, sweep, test: str, reference, theory: bool) -> None:
    """Two legends beside the panels: the colours (the other axes' values), then the line styles."""
    from matplotlib.lines import Line2D

    colours = top.legend([Line2D([], [], color=c, linewidth=2.5) for c in colors], list(groups), fontsize=9,
                         title=", ".join(axis_name(a) for a in sweep.axes[:-1]), loc="upper left",
                         bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0) if sweep.axes[:-1] else None
    gray = "0.35"
    styles = [(Line2D([], [], color=gray, marker="o", markerfacecolor="none", markeredgewidth=1.6, linewidth=0.9),
               f"co-simulation {test}")]
    if theory:
        styles += [(Line2D([], [], color=gray, linestyle="--", linewidth=1.2), "linear theory, lumped-mass lines"),
                   (Line2D([], [], color=gray, linestyle=":", linewidth=2.2), "linear theory, laminar four-pole lines")]
    if reference is not None and reference["status"] == "ok":
        styles += [(Line2D([], [], color="k", linestyle=s, linewidth=1.4), f"{reference_label(sweep)}: {what}")
                   for s, what in (("-", "co-simulation"), (":", "laminar lines"))]
    bottom.legend(*zip(*styles), fontsize=9, loc="lower left", bbox_to_anchor=(1.01, 0.0), borderaxespad=0.0)
    if colours is not None and bottom is top:
        top.add_artist(colours)


def _reference_lines(ax, reference: dict, theory: str | None, measured: str, scale: float) -> None:
    """The reference run's figures as horizontal black lines: co-simulation solid, network dotted."""
    if reference.get(measured) is not None:
        ax.axhline(reference[measured] * scale, color="k", linestyle="-", linewidth=1.4, zorder=0)
    if theory and reference.get(theory) is not None:
        ax.axhline(reference[theory], color="k", linestyle=":", linewidth=1.4, zorder=0)


def plot_bode(path: Path, sweep, records: list[dict], units: dict[str, str], reference: dict | None = None) -> bool:
    """``sweep_bode.png`` (module docstring); ``False`` (nothing written) if no point has curves."""
    from matplotlib.lines import Line2D

    from ..core.results import pyplot

    shown = [r for r in records if r.get("curves")]
    if not shown:
        return False
    plt, key = pyplot(), sweep.axes[-1].parameters[0]
    groups: dict[str, list[dict]] = {}
    for r in shown:
        groups.setdefault(_label(sweep, r, sweep.axes[:-1]), []).append(r)
    by_value = len(groups) <= 4  # a column per combination of the other axes, a colour per value of the last
    groups = groups if by_value else {"": shown}
    name = (lambda r: f"{axis_name(sweep.axes[-1])} = {_given(r)[key]}") if by_value else \
        (lambda r: _label(sweep, r, sweep.axes))
    names = list(dict.fromkeys(name(r) for r in shown))
    colors = dict(zip(names, _colors(plt, len(names))))
    extra = [reference] if reference is not None and reference.get("curves") else []
    fig, axes = plt.subplots(2, len(groups), sharex=True, sharey="row", squeeze=False,
                             figsize=(max(7.5, 4.2 * len(groups)) + 3.5, 7.5))
    for column, (group, rows) in enumerate(groups.items()):
        for r in rows + extra:
            color, c = "k" if r is reference else colors[name(r)], r["curves"]
            for ax, measured in zip(axes[:, column], ("magnitude_db", "phase_deg")):
                ax.semilogx(c["frequency_hz"], c[measured], "-", color=color, linewidth=1.5)
                if c.get(f"network_{measured}") is not None:
                    ax.semilogx(c["frequency_hz"], c[f"network_{measured}"], "--", color=color, linewidth=1.0)
        axes[0, column].set_title(group, fontsize=10)
        axes[1, column].set_xlabel("frequency [Hz]")
        for ax in axes[:, column]:
            ax.grid(True, which="both", alpha=0.3)
    unit = f"({units.get(sweep.output, '?')})/({units.get(sweep.input, '?')})"
    axes[0, 0].set_ylabel(f"|{sweep.output} / {sweep.input}| [dB re 1 {unit}]")
    axes[1, 0].set_ylabel("phase [deg]")
    legend = [(Line2D([], [], color=c, linewidth=2.5), label) for label, c in colors.items()]
    legend += [(Line2D([], [], color="k", linewidth=2.5), reference_label(sweep))] if extra else []
    legend += [(Line2D([], [], color="0.35", linewidth=1.5), "co-simulation (in the test's band)"),
               (Line2D([], [], color="0.35", linestyle="--", linewidth=1.0), "linearised network, laminar lines")]
    axes[0, -1].legend(*zip(*legend), fontsize=9, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle((sweep.description or f"sweep of {sweep.scenario.name}") + "\nfrequency response of each point "
                 "and the linearised network at the input's peak", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return True


def write_responses(path: Path, records: list[dict], reference: dict | None = None) -> bool:
    """``frequency_responses.csv`` (module docstring); ``False`` (nothing written) if no point has curves."""
    rows = [(k, r) for k, r in enumerate(records) if r.get("curves")]
    if reference is not None and reference.get("curves"):
        rows.append(("reference", reference))
    if not rows:
        return False
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(("point",) + RESPONSE_COLUMNS)
        for k, r in rows:
            c = r["curves"]
            columns = [c.get(name) if c.get(name) is not None else [None] * len(c["frequency_hz"])
                       for name in RESPONSE_COLUMNS]
            for values in zip(*columns):
                writer.writerow([k] + [_cell(v) for v in values])
    return True


def write_results(out: Path, sweep, records: list[dict], reference: dict | None, units: dict[str, str],
                  columns: tuple[str, ...]) -> None:
    """``sweep.csv``, ``sweep.png``, ``sweep_bode.png``, ``frequency_responses.csv`` and ``sweep.json``
    (only finite numbers, ``null`` where one is absent) into the folder ``out``."""
    write_table(out / "sweep.csv", sweep, records, columns, units, reference)
    plot_sweep(out / "sweep.png", sweep, records, units, reference)
    plot_bode(out / "sweep_bode.png", sweep, records, units, reference)
    write_responses(out / "frequency_responses.csv", records, reference)
    for r in records + [reference]:
        if r is not None:
            r.pop("curves", None)  # in frequency_responses.csv
    summary = {"scenario": str(sweep.scenario), "description": sweep.description, "input": sweep.input,
               "output": sweep.output, "axes": [list(a.parameters) for a in sweep.axes], "units": units,
               "points": records}
    if reference is not None:
        summary["reference"] = reference
    write_json(out / "sweep.json", summary)


def write_table(path: Path, sweep, records: list[dict], columns: tuple[str, ...], units: dict[str, str],
                reference: dict | None = None) -> None:
    """``sweep.csv`` (module docstring): the grid's parameters in SI, each with its unit in its header
    (``line_a.length [m]``, ``[-]`` for a number without one, none for a text), then ``columns``."""
    parameters = sweep.parameters
    rows = list(enumerate(records)) + ([("reference", reference)] if reference is not None else [])
    texts = {p for p in parameters if any(isinstance(r.get("values", {}).get(p), str) for _, r in rows)}
    header = [p if p in texts else f"{p} [{units.get(p) if units.get(p) not in (None, '', '1') else '-'}]"
              for p in parameters]
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["point", "status"] + header + list(columns) + ["error"])
        for k, r in rows:
            cells = [r.get("values", {}).get(p) for p in parameters] + [r.get(c) for c in columns]
            writer.writerow([k, r["status"]] + [_cell(v) for v in cells] + [r["error"]])


def _cell(value) -> str:
    """A CSV cell: a finite number (10 significant digits), a text, or empty."""
    if value is None or isinstance(value, str):
        return value or ""
    if isinstance(value, (float, np.floating)):
        return f"{value:.10g}" if math.isfinite(value) else ""
    return str(value)
