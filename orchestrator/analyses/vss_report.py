"""``orchestrate vss-check``: the sliding plane's existence conditions (eq 89-90) written out, and
the phase portrait of a run (thesis Figures 78-79).

Files: ``vss_check.json`` (the plant, each condition with its value and bound, whether the plane
exists, and how often the run crossed sigma = 0), ``phase.png`` (x1 against x2, and x1 against x3
for order 3, with the sliding line of an order-2 plane; sigma/c1 against time), and the run's
``results.csv``, ``run.json``, ``plot.png``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from . import control_design as control
from ..core.results import LEGEND_OUTSIDE, display, pyplot, title, write_run
from ..core.strict_json import write_json


def write(out: Path, system, loop: control.Loop, conditions, numerator, denominator, source: str, note: str,
          backend: str = "fmu") -> dict:
    from ..core import runner

    c = loop.controller
    system = system.recording([(c, "error"), (c, "x2"), (c, "x3"), (c, "sigma"), loop.current, loop.measurement])
    prepared, result = runner.simulate(system, backend)
    params = system.instances[c].parameters
    sigma = result[f"{c}.sigma"]
    crossings = int(np.count_nonzero(np.diff(np.sign(sigma[np.abs(sigma) > 0])) != 0))
    data = {
        "scenario": str(system.scenario.path), "controller": c, "plant": {"source": source, "note": note,
                                                                           "numerator": list(numerator),
                                                                           "denominator": list(denominator)},
        "conditions": [dataclasses.asdict(x) for x in conditions],
        "exists": all(x.holds for x in conditions),
        "sigma_crossings": crossings,
        "sigma_crossings_per_second": crossings / (result.time[-1] - result.time[0]),
    }

    def extra(folder: Path) -> None:
        write_json(folder / "vss_check.json", data)
        _phase_plot(folder / "phase.png", system, loop, result, params, data)

    write_run(out, prepared, result, backend, extra=extra)
    return data


def _phase_plot(path: Path, system, loop, result, params, data) -> None:
    plt = pyplot()
    c = loop.controller
    inst = system.instances[c]
    order = int(params["order"])
    u1, s1 = display(inst.unit_of("error"))
    x1 = result[f"{c}.error"] * s1
    x2 = result[f"{c}.x2"]
    x3 = result[f"{c}.x3"]
    n = 3 if order == 3 else 2
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
    ax = axes[0, 0]
    ax.plot(x1, x2 * s1, linewidth=0.8)
    if order == 2:
        line = np.array([np.min(x1), np.max(x1)])
        ax.plot(line, -params["c1"] * line, "k--", linewidth=1, label=f"sliding line x2 = -{params['c1']:g} x1")
        ax.legend(**LEGEND_OUTSIDE)
    ax.set_xlabel(f"x1 = r - c [{u1}]")
    ax.set_ylabel(f"x2 [{u1}/s]")
    ax.set_title("x1 against x2 (thesis Figure 78)", fontsize=10)
    if order == 3:
        ax = axes[0, 1]
        ax.plot(x1, x3 * s1, linewidth=0.8)
        ax.set_xlabel(f"x1 [{u1}]")
        ax.set_ylabel(f"x3 [{u1}/s^2]")
        ax.set_title("x1 against x3 (thesis Figure 79)", fontsize=10)
    ax = axes[0, -1]
    t = result.time
    ax.plot(t * 1e3, result[f"{c}.sigma"] * s1, linewidth=0.8, label="sigma / c1")
    phi = params.get("boundary_layer", 0.0)
    if phi:
        ax.axhspan(-phi * s1, phi * s1, color="C1", alpha=0.2, label="boundary layer")
    ax.axhline(0, color="k", linewidth=0.6)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(f"sigma / c1 [{u1}]")
    ax.set_title(f"sigma crosses 0 {data['sigma_crossings_per_second']:.0f} times per second", fontsize=10)
    ax.legend(**LEGEND_OUTSIDE)
    for a in axes[0]:
        a.grid(True, alpha=0.3)
    verdict = "exists" if data["exists"] else "conditions fail: " + "; ".join(
        x["text"] for x in data["conditions"] if not x["holds"])
    fig.suptitle(f"{title(system)}\nsliding plane {verdict}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
