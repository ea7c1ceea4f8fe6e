"""Result files of a run: ``results.csv``, ``run.json`` and ``plot.png``, written atomically.

- ``results.csv``: first column ``time`` [s], then one column per recorded variable named
  ``<instance>.<variable>``, in SI; the units are in ``run.json``.
- ``run.json``: the scenario, every instance's parameters as set (SI), the step, each line's
  sections and wave-speed deviation, the number of steps, the wall time and package versions.
- ``plot.png``: the recorded variables, one panel per quantity, in engineering units.

Everything is written into a hidden folder beside the target and renamed into place only when
complete, so a failed run never leaves a folder that looks finished (and never destroys the
results of an earlier run).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import platform
import shutil
from importlib import metadata
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .master import Prepared, Result

DISPLAY_UNITS = {
    "A": ("mA", 1e3),
    "Pa": ("MPa", 1e-6),
    "m": ("mm", 1e3),
    "m/s": ("mm/s", 1e3),
    "m3/s": ("L/min", 6e4),
}
QUANTITIES = {"A": "current", "Pa": "pressure", "m": "position", "m/s": "velocity", "m3/s": "flow", "N": "force"}
PACKAGES = ("fmpy", "pythonfmu", "numpy", "scipy", "matplotlib", "pint", "PyYAML")


@contextlib.contextmanager
def atomic_folder(target: Path) -> Iterator[Path]:
    """Yield a fresh hidden folder beside ``target``; on success it replaces ``target``, on an
    exception it is removed and ``target`` is left as it was."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    work = target.parent / f".{target.name}.incomplete-{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        yield work
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    old = None
    if target.exists():
        old = target.parent / f".{target.name}.old-{os.getpid()}"
        target.rename(old)
    work.rename(target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def versions() -> dict[str, str]:
    found = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def run_metadata(prepared: Prepared, result: Result, backend: str) -> dict:
    system = prepared.system
    scenario = system.scenario
    return {
        "scenario": str(scenario.path),
        "description": scenario.description,
        "overrides": list(scenario.overrides),
        "scenario_text": scenario.text,
        "backend": backend,
        "start_time": system.start_time,
        "stop_time": system.stop_time,
        "end_time": float(result.time[-1]),
        "step": prepared.step,
        "steps": result.n_steps,
        "wall_time_s": round(result.wall_time, 4),
        "steps_per_wall_second": round(result.n_steps / result.wall_time, 1) if result.wall_time > 0 else None,
        "lines": {name: {"sections": s.sections, "sections_chosen_from_step": s.sections_chosen,
                         "wave_travel_time": s.wave_travel_time, "wave_speed_deviation": s.wave_speed_deviation}
                  for name, s in prepared.lines.items()},
        "components": {name: {"type": inst.type.name, "parameters": prepared.parameters[name]}
                       for name, inst in system.instances.items()},
        "columns": dict(zip(result.columns, result.units)),
        "versions": versions(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def write_csv(path: Path, result: Result) -> None:
    np.savetxt(path, result.data, delimiter=",", header=",".join(result.columns), comments="", fmt="%.15g")


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend (no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def display(unit: str) -> tuple[str, float]:
    """The engineering unit a quantity in SI ``unit`` is shown in, and the factor to it."""
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def plot(path: Path, result: Result, title: str) -> None:
    """One panel per unit, engineering display units, time in ms for short runs."""
    plt = pyplot()

    groups: dict[str, list[int]] = {}
    for j, unit in enumerate(result.units[1:], start=1):
        groups.setdefault(unit, []).append(j)
    t = result.time
    t_scale, t_unit = (1e3, "ms") if t[-1] - t[0] <= 1.0 else (1.0, "s")
    fig, axes = plt.subplots(len(groups), 1, sharex=True, figsize=(9, 2.3 * len(groups) + 0.8), squeeze=False)
    for ax, (unit, cols) in zip(axes[:, 0], groups.items()):
        shown, scale = display(unit)
        for j in cols:
            ax.plot(t * t_scale, result.data[:, j] * scale, label=result.columns[j], linewidth=1.1)
        quantity = QUANTITIES.get(unit, "value")
        ax.set_ylabel(f"{quantity} [{shown}]" if shown not in ("", "1") else quantity)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel(f"time [{t_unit}]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_run(target: Path, prepared: Prepared, result: Result, backend: str,
              extra: Callable[[Path], None] | None = None) -> Path:
    """Write the three result files into ``target`` atomically, and whatever ``extra`` writes
    into the same folder (an analysis's files); return ``target``."""
    with atomic_folder(target) as work:
        write_csv(work / "results.csv", result)
        (work / "run.json").write_text(json.dumps(run_metadata(prepared, result, backend), indent=2) + "\n")
        system = prepared.system
        plot(work / "plot.png", result, system.scenario.description or system.scenario.path.stem)
        if extra is not None:
            extra(work)
    return Path(target)
