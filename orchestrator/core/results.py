"""Result files of a run: ``results.csv``, ``run.json`` and ``plot.png``, written into a claimed folder.

- ``results.csv``: first column ``time`` [s], then one column per recorded variable named
  ``<instance>.<variable>``, in SI; the units are in ``run.json``. ``orchestrate run`` streams it
  as the rows come (:class:`~orchestrator.core.recording.CsvRecorder`), analyses write it at the end.
- ``run.json``: the scenario, every instance's parameters as set (SI), the step, each line's
  sections and wave-speed deviation, the recording interval, the number of steps, the warnings,
  the wall time and package versions.
- ``plot.png``: the recorded variables, one row of panels per quantity, in engineering units;
  pressures are gauge (0 = atmospheric); the whole run on the left and, where the signals change
  in much less than the run, that window on the right (:func:`figure`); the title says the
  resolved parameters, ``--set`` included.

The folder is claimed and put in place by :mod:`orchestrator.core.output`, so a failed run never
leaves a folder that looks finished and never touches what it did not write.
"""

from __future__ import annotations

import datetime
import platform
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from .figures import DPI, PlotWorker, active_window, chattering, legend_above, line_style, time_axis
from .recording import write_csv as _write_csv
from .strict_json import write_json

if TYPE_CHECKING:
    from .master import Prepared, Result

DISPLAY_UNITS = {
    "A": ("mA", 1e3),
    "Pa": ("MPa", 1e-6),
    "m": ("mm", 1e3),
    "m/s": ("mm/s", 1e3),
    "m3/s": ("L/min", 6e4),
    "m3": ("cm3", 1e6),
}
QUANTITIES = {"A": "current", "Pa": "pressure, gauge", "m": "position", "m/s": "velocity", "m3/s": "flow",
              "N": "force", "m3": "volume", "m/s^2": "acceleration", "(m/s)/s": "acceleration"}
PACKAGES = ("fmpy", "pythonfmu", "numpy", "scipy", "matplotlib", "pint", "PyYAML", "tqdm")
TITLE_CHARACTERS = 110
"""A title line is cut at this many characters (a description may be long)."""
LEGEND_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}
"""Where legends go: beside the panel, off the data."""
EDGE_PAD, PANEL_PAD = 0.72, 1.08
"""``plot.png``'s layout: its edge (0.1 in at the font's 10 pt) and between the panels, in font sizes
(the figure is laid out tight once, then saved as it is)."""
PNG_COMPRESSION = 1
"""zlib's level for ``plot.png``: the fastest (the file about a tenth larger than at the default 6)."""


def versions() -> dict[str, str]:
    """The versions a result was made with, for ``run.json``.

    Returns
    -------
    dict[str, str]
        ``python`` and each of :data:`PACKAGES` -> its version (``"not installed"`` if missing).
    """
    from importlib import metadata

    found = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def run_metadata(prepared: Prepared, result: Result, backend: str) -> dict:
    """The content of ``run.json`` (see the module docstring).

    Parameters
    ----------
    prepared : Prepared
        The set-up: the scenario, the step [s], each line's sections, every parameter as set (SI).
    result : Result
        The run: steps, rows, warnings, wall time [s] and the columns' units.
    backend : str
        The backend's name (``"fmu"``, ``"in-process"``).

    Returns
    -------
    dict
        JSON-ready; times in s, ``end_time`` being ``start_time + steps * step``.
    """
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
        "end_time": system.start_time + result.n_steps * prepared.step,
        "step": prepared.step,
        "steps": result.n_steps,
        "output_interval": result.output_every * prepared.step,
        "output_every_steps": result.output_every,
        "rows": result.rows,
        "max_steps": system.max_steps,
        "warnings": list(result.warnings),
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
    """``results.csv`` of a result in memory (:func:`orchestrator.core.recording.write_csv`).

    Parameters
    ----------
    path : Path
        The file to write.
    result : Result
        Its columns and data, SI.
    """
    _write_csv(path, result.columns, result.data)


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend (no screen needed).

    Returns
    -------
    module
        ``matplotlib.pyplot``, imported on the first call, not with this module.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def agg_figure(**options):
    """A :class:`matplotlib.figure.Figure` (of ``options``: ``figsize`` [in]) at :data:`DPI` on the
    file-only Agg canvas, without pyplot (closing it with ``pyplot().close`` is harmless, not needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(dpi=DPI, **options)
    FigureCanvasAgg(fig)
    return fig


def display(unit: str) -> tuple[str, float]:
    """The engineering unit a quantity in SI ``unit`` is shown in, and the factor to it.

    Parameters
    ----------
    unit : str
        An SI unit as the model description names it, e.g. ``"Pa"`` or ``"m3/s"``.

    Returns
    -------
    shown : str
        The unit shown (``"MPa"``; ``unit`` itself where :data:`DISPLAY_UNITS` has none).
    factor : float
        What an SI value is multiplied by to be in ``shown`` (``1e-6``).
    """
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def short(text: str, limit: int = TITLE_CHARACTERS) -> str:
    """``text`` on one line, cut to ``limit`` characters.

    Parameters
    ----------
    text : str
        Any text (a description); its white space is folded to single spaces.
    limit : int, optional
        The most characters, ``...`` included (default :data:`TITLE_CHARACTERS`).

    Returns
    -------
    str
    """
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _engineering(value: float, unit: str) -> str:
    shown, scale = display(unit)
    return f"{value * scale:.4g} {shown}" if shown not in ("", "1") else f"{value:.4g}"


def parameter_summary(system, sections: dict[str, int] | None = None) -> str:
    """The resolved values a reader of a plot needs first: each line's length, bore and sections
    (``sections``: as the run set them), each source's kind and size, the supply pressure, the
    piston's mass.

    Parameters
    ----------
    system : System
        The resolved system.
    sections : dict[str, int], optional
        Each line's sections as the run set them (else as the scenario gives them, or ``auto``).

    Returns
    -------
    str
        ``"; "``-separated, in engineering units (``line_a 254 mm x 6.35 mm, 4 sections; ...``).
    """
    parts = []
    for name, inst in system.instances.items():
        p, kind = inst.parameters, inst.type.name
        if inst.type.is_line:
            n = (sections or {}).get(name) or p.get("sections") or "auto"
            parts.append(f"{name} {_engineering(p['length'], 'm')} x {_engineering(p['diameter'], 'm')}, {n} sections")
        elif kind == "SignalSource":
            parts.append(f"{name} {p.get('kind', '')} {_engineering(p.get('amplitude', 0.0), inst.unit_of('y'))}")
        elif kind == "Servovalve":
            parts.append(f"supply {_engineering(p['supply_pressure'], 'Pa')}")
        elif kind == "Cylinder":
            parts.append(f"mass {p['mass']:.4g} kg")
        elif "Kp" in p:
            parts.append(f"{name} {kind.removesuffix('Controller')}")
    return "; ".join(parts)


def title(system, what: str = "", sections: dict[str, int] | None = None) -> str:
    """Two lines: the scenario (its description, the ``--set`` changes), then the resolved
    parameters (:func:`parameter_summary`).

    Parameters
    ----------
    system : System
        The resolved system.
    what : str, optional
        What the plot shows, put before the first line (``"sweep"``).
    sections : dict[str, int], optional
        As :func:`parameter_summary` takes it.

    Returns
    -------
    str
        The title; just the first line if there is no summary.
    """
    scenario = system.scenario
    first = short(scenario.description or scenario.path.stem)
    if scenario.overrides:
        first = short(f"{first} [changed: {', '.join(scenario.overrides)}]", 2 * TITLE_CHARACTERS)
    if what:
        first = f"{what}: {first}"
    summary = short(parameter_summary(system, sections), 2 * TITLE_CHARACTERS)
    return f"{first}\n{summary}" if summary else first


def plot(path: Path, result: Result, title_text: str) -> None:
    """Write ``plot.png``: :func:`figure` as a PNG.

    Parameters
    ----------
    path : Path
        The PNG file to write.
    result : Result
        The record; its time column is the x axis.
    title_text : str
        The figure's title (:func:`title`).
    """
    figure(result, title_text).savefig(path, dpi=DPI, pil_kwargs={"compress_level": PNG_COMPRESSION})


def figure(result: Result, title_text: str):
    """The run's figure: one row of panels per unit, in engineering display units, the whole run
    on the left and, where the signals change in much less than the run
    (:func:`~orchestrator.core.figures.active_window`), that detail on the right, shaded on the left.

    Each trace of a panel has its own colour, dash and width (the later thinner and on top), a
    chattering one is thin and beneath; the legends are inside the detail's (else the run's) panels.

    Parameters
    ----------
    result : Result
        The record (for a streamed run, the plot's copy: every row, or an envelope).
    title_text : str
        The figure's title (:func:`title`).

    Returns
    -------
    matplotlib.figure.Figure
        Open: the caller saves and closes it.
    """
    groups: dict[str, list[int]] = {}
    for j, unit in enumerate(result.units[1:], start=1):
        groups.setdefault(unit, []).append(j)
    t = result.time
    window = active_window(t, result.data[:, 1:]) if len(t) else None
    spans = [(t[0], t[-1]) if len(t) else (0.0, 0.0)] + ([window] if window else [])
    fig = agg_figure(figsize=(13.0 if window else 10.0, 2.4 * len(groups) + 1.2))
    axes = fig.subplots(len(groups), len(spans), sharex="col", squeeze=False,
                        gridspec_kw={"width_ratios": [1.0, 2.2][:len(spans)]})
    busy = {j: chattering(result.data[:, j]) for cols in groups.values() for j in cols}
    for c, (lo, hi) in enumerate(spans):
        ts, tu = time_axis(hi - lo)
        rows = slice(max(int(np.searchsorted(t, lo)) - 1, 0), int(np.searchsorted(t, hi, "right")) + 1)
        for ax, (unit, cols) in zip(axes[:, c], groups.items()):
            _panel(ax, t[rows] * ts, result, rows, cols, unit, busy)
            if c:
                ax.set_xlim(lo * ts, hi * ts)
                ax.ticklabel_format(axis="x", useOffset=False)
            elif window:
                ax.axvspan(window[0] * ts, window[1] * ts, color="0.88", linewidth=0, zorder=0)
        axes[-1, c].set_xlabel(f"time [{tu}]")
    _column_titles(axes[0], result, window)
    fig.suptitle(title_text, fontsize=9)
    fig.tight_layout(pad=EDGE_PAD, h_pad=PANEL_PAD, w_pad=PANEL_PAD)
    fig.set_layout_engine(None)  # laid out: saving it draws it once, not a second time for a layout engine
    legend_above(fig, axes[:, -1])
    return fig


def _panel(ax, t, result: Result, rows: slice, cols: list[int], unit: str, busy: dict[int, bool]) -> None:
    shown, scale = display(unit)
    for k, j in enumerate(cols):
        ax.plot(t, result.data[rows, j] * scale, label=result.columns[j], **line_style(k, busy[j]))
    ax.set_ylabel(f"{QUANTITIES.get(unit, 'value')} [{shown or '1'}]", fontsize=9)
    ax.grid(True, alpha=0.3)


def _column_titles(top, result: Result, window: tuple[float, float] | None) -> None:
    whole = "whole run"
    if result.rows > len(result.data):
        whole += f" ({result.rows:,} rows: each bucket's minimum and maximum)"
    if window:
        ts, tu = time_axis(window[1] - window[0])
        top[0].set_title(whole, fontsize=8.5)
        top[1].set_title(f"where the signals change: {window[0] * ts:.4g} to {window[1] * ts:.4g} {tu} "
                         f"(shaded on the left)", fontsize=8.5)
    elif whole != "whole run":
        top[0].set_title(whole, fontsize=8.5)


def write_run(folder: Path, prepared: Prepared, result: Result, backend: str,
              extra: Callable[[Path], None] | None = None, plotter: PlotWorker | None = None) -> Path:
    """Write the three result files into ``folder``, ``results.csv`` unless the run streamed it there.

    Parameters
    ----------
    folder : Path
        Made if missing; a claimed result folder (:mod:`orchestrator.core.output`).
    prepared : Prepared
        The run's set-up.
    result : Result
        Its record.
    backend : str
        The backend's name, for ``run.json``.
    extra : callable, optional
        ``extra(folder)`` writes an analysis's files too.
    plotter : PlotWorker, optional
        Draws ``plot.png`` (started before the run); without one, or if it fails, it is drawn here.

    Returns
    -------
    Path
        ``folder``.

    Raises
    ------
    ValueError
        If the run streamed its record to a ``results.csv`` other than ``folder``'s.
    """
    folder = Path(folder)
    folder.mkdir(exist_ok=True)
    if result.streamed_to is None:
        write_csv(folder / "results.csv", result)
    elif Path(result.streamed_to).resolve() != (folder / "results.csv").resolve():
        raise ValueError(f"the run streamed its record to {result.streamed_to}, not into {folder}")
    write_json(folder / "run.json", run_metadata(prepared, result, backend))
    sections = {name: setup.sections for name, setup in prepared.lines.items()}
    text = title(prepared.system, sections=sections)
    if plotter is None or not plotter.plot(folder / "plot.png", result, text):
        plot(folder / "plot.png", result, text)
    if extra is not None:
        extra(folder)
    return folder
