"""``orchestrate calibrate``'s files and figures, from a :class:`~orchestrator.analyses.calibration_fit.Fit`.

Into the result folder:

- ``calibration.json``: the fitted values with their standard errors, units, starts, bounds and
  whether each ended at a bound; the correlation matrix; each compared output's NRMSE and largest
  error; the verdict (``good``, or ``poor`` with the reasons); how the fit ended, its evaluations
  and runs;
- ``parameters.csv``: the fitted values, one row each; ``history.csv``: every evaluation's values,
  cost and NRMSEs;
- ``<case>/scenario.yaml``: the case's scenario with its changes and the fitted parameters, which
  ``orchestrate run`` takes (the scenario it started from is not touched); ``<case>/fit.csv``: the
  measured and fitted outputs at the record's samples;
- ``fit.png``: measured against fitted and the residuals, for each compared output;
  ``correlation.png``: the parameters' correlations.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..core.figures import DPI
from ..core.reading import read_yaml
from ..core.results import display, pyplot
from ..core.strict_json import write_json
from .calibration_fit import Fit, Target


def curve(fit: Fit, target: Target) -> np.ndarray | None:
    """The fitted output at the target's samples (with the delay), None where its run failed."""
    answer = fit.final.curves.get(target.case)
    if answer is None or isinstance(answer, str):
        return None
    time, y = answer[target.output]
    return np.interp(target.time - fit.values.get("delay", 0.0), time, y)


def summary(fit: Fit, wall_time: float, backend: str) -> dict:
    """``calibration.json``'s content."""
    calibration = fit.setup.calibration
    free = []
    for f in fit.setup.free:
        value, error = fit.values[f.target], fit.errors[f.target]
        free.append({"name": f.target, "value": value, "unit": f.unit, "standard_error": _finite(error),
                     "relative_error": _finite(error / abs(value)) if value else None, "start": f.start,
                     "bounds": [f.lower, f.upper], "scale": "log" if f.log else "linear", "at_bound": fit.at_bound(f)})
    outputs = []
    for t in fit.setup.targets:
        fitted = curve(fit, t)
        largest = float(np.max(np.abs(fitted - t.measured))) if fitted is not None else None
        outputs.append({"case": t.case, "output": t.output, "column": t.column, "unit": t.unit, "weight": t.weight,
                        "samples": len(t.time), "window": [float(t.time[0]), float(t.time[-1])],
                        "nrmse": _finite(fit.final.nrmse[(t.case, t.output)]), "largest_error": largest,
                        "second_order": _second_order(fit, t, fitted)})
    names = [f.target for f in fit.setup.free]
    correlation = [[_finite(v) for v in row] for row in np.asarray(fit.correlation, dtype=float)]
    poor = fit.poor
    return {"calibration": str(calibration.path), "description": calibration.description,
            "verdict": "poor" if poor else "good", "reasons": poor, "goal_nrmse": calibration.goal,
            "status": fit.status, "message": fit.message, "parameters": free,
            "correlation": {"names": names, "matrix": correlation}, "outputs": outputs,
            "evaluations": len(fit.history), "runs": fit.runs, "wall_time": wall_time, "backend": backend}


def _second_order(fit: Fit, t: Target, fitted) -> dict | None:
    """The measured and the fitted response's second-order models, where the case's input steps."""
    from .system_identification import second_order_step

    step_at = next(c.step_at for c in fit.setup.calibration.cases if c.label == t.case)
    if step_at is None:
        return None
    out = {}
    for name, y in (("measured", t.measured), ("fitted", fitted)):
        if y is None:
            continue
        try:
            model = second_order_step(t.time, y, step_at, 1.0)
        except (ValueError, RuntimeError, ArithmeticError):
            continue
        out[name] = {"damping_ratio": model.damping_ratio, "natural_frequency_hz": model.natural_frequency_hz,
                     "numerator": list(model.numerator), "denominator": list(model.denominator)}
    return out


def _finite(v):
    return float(v) if v is not None and math.isfinite(v) else None


def write(folder: Path, fit: Fit, wall_time: float, backend: str) -> dict:
    """Every file of the module docstring into ``folder``; ``calibration.json``'s content."""
    data = summary(fit, wall_time, backend)
    write_json(folder / "calibration.json", data)
    _parameters_csv(folder / "parameters.csv", data["parameters"])
    _history_csv(folder / "history.csv", fit)
    for label in fit.setup.systems:
        (folder / label).mkdir()
        _fit_csv(folder / label / "fit.csv", fit, [t for t in fit.setup.targets if t.case == label])
        (folder / label / "scenario.yaml").write_text(calibrated_scenario(fit, label), encoding="utf-8")
    _plot_fit(folder / "fit.png", fit, data)
    _plot_correlation(folder / "correlation.png", fit)
    return data


def _parameters_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["name", "value", "unit", "standard_error", "relative_error", "at_bound", "start", "lower",
                      "upper", "scale"])
        for r in rows:
            out.writerow([r["name"], repr(r["value"]), r["unit"], r["standard_error"], r["relative_error"],
                          r["at_bound"], repr(r["start"]), repr(r["bounds"][0]), repr(r["bounds"][1]), r["scale"]])


def _history_csv(path: Path, fit: Fit) -> None:
    names = [f.target for f in fit.setup.free]
    keys = [(t.case, t.output) for t in fit.setup.targets]
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["evaluation", "cost", *names, *(f"nrmse {case} {output}" for case, output in keys), "errors"])
        for k, ev in enumerate(fit.history, start=1):
            errors = " | ".join(f"{c}: {e}" for c, e in ev.errors.items())
            out.writerow([k, repr(ev.cost), *(repr(ev.values[n]) for n in names),
                          *(repr(ev.nrmse[key]) for key in keys), errors])


def _fit_csv(path: Path, fit: Fit, targets: list[Target]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["output", "column", "time [s]", "measured", "fitted", "unit"])
        for t in targets:
            fitted = curve(fit, t)
            for k, (time, m) in enumerate(zip(t.time, t.measured)):
                out.writerow([t.output, t.column, repr(float(time)), repr(float(m)),
                              repr(float(fitted[k])) if fitted is not None else "", t.unit])


def calibrated_scenario(fit: Fit, label: str) -> str:
    """The case's scenario as YAML text, its ``set:`` and the fitted parameters written in."""
    import yaml

    case = next(c for c in fit.setup.calibration.cases if c.label == label)
    data, _, _ = read_yaml(case.scenario, "scenario")
    data = _plain(data)
    changes = [(target, value.raw) for target, value in case.changes]
    changes += [(target, fit.values[f.target]) for f in fit.setup.parameters for target in f.targets]  # SI numbers
    for target, raw in changes:
        instance, dot, name = target.partition(".")
        if not dot:
            data[target] = raw
        else:
            component = data["components"][instance]
            component["parameters"] = dict(component.get("parameters") or {}, **{name: raw})
    nrmse = ", ".join(f"{output} {100 * e:.3g} %" for (c, output), e in fit.final.nrmse.items() if c == label)
    fitted = "".join(f"#   {', '.join(f.targets)} = {fit.values[f.target]!r} {f.unit} (+- {fit.errors[f.target]:.3g})\n"
                     for f in fit.setup.parameters)
    header = (f"# Calibrated by orchestrate calibrate {fit.setup.calibration.path.name} (case {label!r}): "
              f"{case.scenario.name} with the case's changes and the fitted parameters, in SI:\n{fitted}"
              f"# NRMSE {nrmse}; the fit: {fit.status}.\n")
    if "delay" in fit.values:
        header += (f"# The fitted delay, {fit.values['delay'] * 1e3:.4g} ms, is not in the scenario: shift its "
                   f"responses by it.\n")
    return header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def _plain(data):
    """A YAML mapping as read (with its lines) as plain dicts and lists, for :func:`yaml.safe_dump`."""
    if isinstance(data, dict):
        return {str(k): _plain(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_plain(v) for v in data]
    return data


def _plot_fit(path: Path, fit: Fit, data: dict) -> None:
    plt = pyplot()
    targets = fit.setup.targets
    fig, axes = plt.subplots(2, len(targets), figsize=(5.5 * len(targets), 6.5), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1]}, sharex="col")
    for k, (t, item) in enumerate(zip(targets, data["outputs"])):
        fitted = curve(fit, t)
        unit, scale = display(t.unit)
        top, bottom = axes[0, k], axes[1, k]
        top.plot(t.time, t.measured * scale, ".", ms=2.5, color="0.45", label=f"measured ({t.column})")
        if fitted is not None:
            top.plot(t.time, fitted * scale, "-", lw=1.4, color="C0", label="calibrated model")
            bottom.plot(t.time, (fitted - t.measured) * scale, "-", lw=0.9, color="C3")
        nrmse = item["nrmse"]
        top.set_title(f"{t.case}: {t.output}, NRMSE " + (f"{100 * nrmse:.3g} %" if nrmse is not None else "failed"),
                      fontsize=10)
        top.set_ylabel(f"{t.output} [{unit}]")
        top.legend(fontsize=8, loc="best")
        top.grid(alpha=0.3)
        bottom.axhline(0.0, color="0.6", lw=0.8)
        bottom.set_ylabel(f"fitted - measured [{unit}]")
        bottom.set_xlabel("time [s]")
        bottom.grid(alpha=0.3)
    verdict = "good fit" if not data["reasons"] else "POOR FIT: " + "; ".join(data["reasons"])[:140]
    fig.suptitle(f"{fit.setup.calibration.path.name}: {verdict}", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _plot_correlation(path: Path, fit: Fit) -> None:
    plt = pyplot()
    names = [f.target for f in fit.setup.free]
    matrix = np.asarray(fit.correlation, dtype=float)
    fig, ax = plt.subplots(figsize=(4.5 + 1.4 * len(names), 2.8 + 1.0 * len(names)))
    image = ax.imshow(np.nan_to_num(matrix), vmin=-1, vmax=1, cmap="RdBu_r")
    for i in range(len(names)):
        for j in range(len(names)):
            ax.text(j, i, "n/a" if not np.isfinite(matrix[i, j]) else f"{matrix[i, j]:+.2f}", ha="center",
                    va="center", fontsize=9)
    labels = [f"{n}\n{_value_text(fit, f)}" for n, f in zip(names, fit.setup.free)]
    ax.set_xticks(range(len(names)), names, fontsize=8, rotation=25, ha="right")
    ax.set_yticks(range(len(names)), labels, fontsize=8)
    fig.colorbar(image, ax=ax, label="correlation [1]", shrink=0.8)
    ax.set_title("correlations of the fitted values", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _value_text(fit: Fit, free) -> str:
    value, error = fit.values[free.target], fit.errors[free.target]
    unit, scale = display(free.unit)
    spread = f" +- {error * scale:.3g}" if math.isfinite(error) else " (undetermined)"
    return f"{value * scale:.4g}{spread} {unit}"
