"""``orchestrate tune``: Ziegler-Nichols and Powell/ISE tuning of a scenario's PID, written out.

Files in the result folder:

- ``gains.json``: the reaction curve (R_s, L_d, the step current), the Ziegler-Nichols P, PI and
  PID gains with the ISE and figures of each, Powell's start and best gains with theirs, the
  number of evaluations, and the best of all; gains in SI with their units;
- ``history.csv``: every evaluation, ``n, phase, Kp, Ki, Kd, ise, status``: the seeds of
  ``--seed-grid`` (phase ``seed``), then Powell's (``powell``; Tables X and XI);
- ``reaction.png``: the open-loop step response with its steepest tangent (Figure 12);
- ``tune.png``: the ISE of each evaluation, and the responses with the start, Ziegler-Nichols
  and best gains against the reference.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from . import control_design as control
from ..core.results import LEGEND_OUTSIDE, display, pyplot, title
from ..core.strict_json import write_json


def gain_units(system, loop: control.Loop) -> dict[str, str]:
    inst = system.instances[loop.controller]
    return {g: inst.unit_of(g) for g in control.GAINS}


def _block(ev: control.Evaluation | None) -> dict | None:
    if ev is None:
        return None
    return {"gains": ev.gains, "ise": _finite(ev.figures.get("ise")), "status": ev.status, "error": ev.error,
            "figures": {k: _finite(v) for k, v in ev.figures.items()}}


def _finite(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def summary(system, loop: control.Loop, tuning: control.Tuning, method: str) -> dict:
    rc = tuning.reaction
    candidates = {f"ziegler-nichols {k}": e for k, e in tuning.ziegler_nichols.items()}
    if tuning.best is not None and method == "powell":
        candidates["powell"] = tuning.best
    ok = {k: e for k, e in candidates.items() if e.status == "ok"}
    best = min(ok, key=lambda k: ok[k].figures["ise"]) if ok else None
    return {
        "scenario": str(system.scenario.path), "controller": loop.controller, "method": method,
        "measurement": ".".join(loop.measurement), "reference": ".".join(loop.reference),
        "units": {**gain_units(system, loop), "ise": f"({system.instances[loop.controller].unit_of('error')})^2*s"},
        "reaction_curve": {"step_current": tuning.step_current, "R_s": rc.slope, "L_d": rc.delay,
                           "steepest_at": rc.time},
        "ziegler_nichols": {k: _block(e) for k, e in tuning.ziegler_nichols.items()},
        "powell": None if method != "powell" else {
            "start": _block(tuning.start), "best": _block(tuning.best), "evaluations": len(tuning.history),
            "message": tuning.message, "seeds": len(tuning.seeds)},
        "best": None if best is None else {"method": best, "gains": ok[best].gains, "ise": ok[best].figures["ise"]},
    }


def write_result(out: Path, system, loop: control.Loop, tuning: control.Tuning, method: str, step_current: float,
                 backend: str = "fmu") -> dict:
    """Run again, keeping their responses, the start, the Ziegler-Nichols loops and Powell's best,
    and the open-loop step; write it all into the folder ``out`` (:func:`write`)."""
    evaluations = ([("start", tuning.start)] if tuning.start is not None else []) + \
        [(f"Ziegler-Nichols {k}", e) for k, e in tuning.ziegler_nichols.items()] + \
        ([("Powell best", tuning.best)] if method == "powell" and tuning.best is not None else [])
    keep = {label: control.evaluate(system, loop, {(loop.controller, g): v for g, v in ev.gains.items()}, backend,
                                    keep=True)
            for label, ev in evaluations}
    reaction = control.open_loop_step(system, loop, step_current, backend)
    return write(out, system, loop, tuning, method, keep, reaction)


def write(out: Path, system, loop: control.Loop, tuning: control.Tuning, method: str,
          curves: dict[str, control.Evaluation], reaction: tuple[np.ndarray, np.ndarray]) -> dict:
    """Write the tuning into the folder ``out``; ``curves`` are kept evaluations to plot."""
    data = summary(system, loop, tuning, method)
    work = Path(out)
    work.mkdir(parents=True, exist_ok=True)
    write_json(work / "gains.json", data)
    with open(work / "history.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["n", "phase", *control.GAINS, "ise", "status"])
        rows = [("seed", ev) for ev in tuning.seeds] + [("powell", ev) for ev in tuning.history]
        for n, (phase, ev) in enumerate(rows, start=1):
            w.writerow([n, phase, *(f"{ev.gains[g]:.10g}" for g in control.GAINS),
                        f"{ev.figures['ise']:.10g}" if math.isfinite(ev.figures["ise"]) else "", ev.status])
    _reaction_plot(work / "reaction.png", system, loop, tuning, *reaction)
    _tune_plot(work / "tune.png", system, loop, tuning, curves, method)
    return data


def _reaction_plot(path: Path, system, loop, tuning, t, y) -> None:
    plt = pyplot()
    rc = tuning.reaction
    unit = system.instances[loop.measurement[0]].unit_of(loop.measurement[1])
    shown, scale = display(unit)
    fig, ax = plt.subplots(figsize=(8, 4.2))
    ax.plot(t * 1e3, y * scale, label=f"{'.'.join(loop.measurement)}, {tuning.step_current * 1e3:g} mA step")
    tt = np.array([t[0] + rc.delay, 2 * rc.time - t[0] - rc.delay])
    ax.plot(tt * 1e3, (y[0] + rc.slope * tuning.step_current * (tt - rc.delay - t[0])) * scale, "--",
            label=f"steepest tangent: R_s = {rc.slope:.4g} {unit}/(s A), L_d = {rc.delay * 1e3:.3g} ms")
    ax.axvline((t[0] + rc.delay) * 1e3, color="0.6", linewidth=0.8)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(f"{'.'.join(loop.measurement)} [{shown}]")
    ax.set_title("Open-loop step response and its steepest tangent (Ziegler-Nichols, thesis Figure 12)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(**LEGEND_OUTSIDE)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _tune_plot(path: Path, system, loop, tuning, curves, method) -> None:
    plt = pyplot()
    unit = system.instances[loop.measurement[0]].unit_of(loop.measurement[1])
    shown, scale = display(unit)
    panels = 2 if method == "powell" and tuning.history else 1
    fig, axes = plt.subplots(panels, 1, figsize=(9, 3.6 * panels), squeeze=False)
    ax = axes[0, 0]
    first = True
    for label, ev in curves.items():
        if ev.result is None:
            continue
        t = ev.result.time
        if first:
            ax.plot(t * 1e3, ev.result[".".join(loop.reference)] * scale, "k--", linewidth=1, label="reference")
            first = False
        ise = ev.figures.get("ise", math.nan)
        ax.plot(t * 1e3, ev.result[".".join(loop.measurement)] * scale, linewidth=1.1, label=f"{label} (ISE {ise:.3g})")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(f"{'.'.join(loop.measurement)} [{shown}]")
    ax.set_title(f"Closed-loop responses: {title(system)}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(**LEGEND_OUTSIDE)
    if panels == 2:
        ax = axes[1, 0]
        j = [ev.figures["ise"] for ev in tuning.history]
        n = np.arange(1, len(j) + 1)
        ok = np.isfinite(j)
        ax.semilogy(n[ok], np.array(j)[ok], ".-", linewidth=0.8, label="Powell evaluations")
        for k, ev in tuning.ziegler_nichols.items():
            if math.isfinite(ev.figures["ise"]):
                ax.axhline(ev.figures["ise"], linestyle=":", linewidth=1, color={"P": "C3", "PI": "C2"}.get(k, "C1"),
                           label=f"Ziegler-Nichols {k}")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(f"ISE [({system.instances[loop.controller].unit_of('error')})^2 s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(**LEGEND_OUTSIDE)
        ax.set_title("ISE of each co-simulation (thesis Tables X-XI)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
