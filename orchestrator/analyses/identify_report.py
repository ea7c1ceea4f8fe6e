"""``orchestrate identify``: run a scenario, pulse-test it, estimate a model, compare the linear models.

Into the result folder, besides what ``orchestrate run`` writes:

- ``frequency_response.csv``: ``frequency_hz``, ``magnitude_db``, ``phase_deg`` (unwrapped) of
  output over input, over the trusted band only;
- ``identified.json``: the estimated second-order model (``natural_frequency_hz``,
  ``damping_ratio``, the discrete coefficients, the continuous numerator and denominator), its
  least-squares cross-check, the pulse test's band and resonances, and the linear models'
  figures at the operating current;
- ``estimation_history.csv``: the recursive estimate after every sample (as Table IX);
- ``bode.png``: the pulse-test response against the lumped-mass model and the network with
  lossless and with laminar lines (Figures 61-69);
- ``estimation.png``: the co-simulation's output, the estimated discrete model's and its
  continuous form's response to the same input (Figure 70);
- ``linear_vs_cosim.png``: the co-simulation against the lumped-mass linear model driven by the
  same input (Figures 14-15, 30, 41-42).

Every JSON number is finite (``null`` where one is absent). :func:`variable_problems` checks the
input and output; the command checks the rest against the scenario before anything runs
(:func:`orchestrator.commands.identify.check`: samples, frequencies, work, current).

**Why the pulse test sits below the linear models at low frequency** (measured on
``pulse_test.yaml``, the co-simulation's response at 1 Hz against the lumped-mass model's steady
gain; the network models agree with it there). The pulse test's low end is the piston's final
displacement per charge, ``x(T) / integral(i)``. The linear models are linearised about both
chambers at ``Ps/2`` (each metering edge drops ``(Ps - Pt - P_L)/2``) for a small signal; the
thesis's pulse test starts with every pressure at zero gauge and is a 10 mA pulse. Chamber B at
0 Pa cannot drain to the tank until the piston has compressed it, so the chambers fill towards a
mean of 1.1 MPa instead of sitting at 1.72 MPa: -2.8 dB (-4.1 dB at 1 mA, -3.7 dB at 20 mA). Started
at ``Ps/2`` (``initial_pressure`` of the valve's ports, the lines and the chambers) the offset is
what the pulse's amplitude leaves: -1.6 dB at 10 mA, -0.8 dB at 5 mA, -0.1 dB at 2 mA, +0.2 dB at
1 mA (the load pressure of the piston's acceleration takes part of the orifices' drop). The
Coulomb friction moves it by less than 0.3 dB (0.05 to 0.2 of the weight); without it the piston
does not settle within the record. The 5 mA step test, whose valve stays open about the current
the models linearise at, agrees within 0.01 dB. Not a defect of either model: ``bode.png`` says it
in a note when the offset is larger than :data:`OFFSET_NOTE_DB`.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from pathlib import Path

import numpy as np
from scipy import signal

from ..core import runner
from ..core.errors import Location, Problem, ScenarioError
from ..core.results import LEGEND_OUTSIDE, display, pyplot, title, write_run
from ..core.strict_json import finite, write_json
from ..core.system import System
from . import INPUT, OUTPUT
from . import system_identification as ident
from .linear_models import linear_block, servo_parts

DPI = 110
"""The figures' resolution [dots per inch]: they are laid out at it, so what is measured is what is saved."""
OFFSET_NOTE_DB = 1.0
"""[dB] ``bode.png`` explains a low-frequency offset from the linear models larger than this."""


@dataclasses.dataclass(frozen=True)
class Settings:
    input: str = INPUT
    output: str = OUTPUT
    band_db: float = 20.0
    f_max: float | None = None
    """[Hz] top of the frequency grid (default: 1 kHz or a quarter of the sampling rate)."""
    points: int = 1000
    estimation_step: float = 1e-3
    """[s] the step the discrete model is estimated at (the thesis's 1 ms)."""
    estimation_start: float = 0.0
    """[s] where the estimation data begin (the thesis began after the response delay)."""
    current: float | None = None
    """[A] operating current of the linear models (default: the input's largest magnitude)."""
    initial: tuple[float, float, float] = (-2.0, 0.93, 0.0)
    """Initial estimate ``(a1, a2, b)`` of the orthogonal projection, ``b`` in output/input SI units."""
    p0: float = 1e6
    """``P(0) = p0 I`` of the orthogonal projection, for the data scaled to unit peak."""
    gain_offset: float = 1.0
    """The 1 of eq 77-78; 0 is the exact projection of the thesis's program (Appendix J)."""


def _option(option: str, value: str, message: str) -> Problem:
    return Problem(Location(option, None, value), message)


def variable_problems(system: System, settings: Settings) -> tuple[list[Problem], list[tuple[str, str]]]:
    """The problems of ``--input`` and ``--output`` (each a variable of the system, two different
    signals), and the two as ``(instance, variable)``."""
    problems, refs = [], []
    for option, ref in (("--input", settings.input), ("--output", settings.output)):
        instance, _, variable = ref.partition(".")
        inst = system.instances.get(instance)
        if inst is None:
            problems.append(_option(option, ref, f"no component {instance!r} in the scenario; "
                                                 f"components: {', '.join(system.instances)}"))
            continue
        names = inst.type.inputs + inst.type.outputs
        if variable not in names:
            problems.append(_option(option, ref, f"{instance} ({inst.type.name}) has no input or output "
                                                 f"{variable!r}; variables: {', '.join(names)}"))
            continue
        refs.append((instance, variable))
    if len(refs) == 2 and settings.input == settings.output:
        problems.append(_option("--output", settings.output, "is the input itself (--input): the output must be "
                                                             "another variable, e.g. cylinder.v or cylinder.x"))
    elif len(refs) == 2:
        for link in system.links:
            if {tuple(link.src), tuple(link.dst)} == set(refs):
                problems.append(_option("--output", settings.output,
                                        f"is the same signal as the input {settings.input} (connected "
                                        f"{'.'.join(link.src)} -> {'.'.join(link.dst)}): the output must be "
                                        f"another variable, e.g. cylinder.v or cylinder.x"))
    return problems, refs


def identify(system: System, settings: Settings, out: Path, backend: str = "fmu", progress=None) -> dict:
    """Run ``system``, identify it and write everything into ``out``; return ``identified.json``.
    Its input and output are checked here, the rest of ``settings`` by the command."""
    problems, refs = variable_problems(system, settings)
    if problems:
        raise ScenarioError(problems)
    system = system.recording(refs)
    prepared, result = runner.simulate(system, backend, progress)
    t, u, y = result.time, result[settings.input], result[settings.output]
    if not np.any(u):
        raise ScenarioError([Problem(Location("--input", None, settings.input),
                                     "the input is zero throughout the run: nothing to identify")])
    grid = (np.linspace(settings.f_max / settings.points, settings.f_max, settings.points)
            if settings.f_max is not None else None)
    response = ident.pulse_test(t, u, y, grid, settings.band_db)
    resonances = response.resonances()

    start = settings.estimation_start
    ys, us = ident.sample(t, y, settings.estimation_step, start), ident.sample(t, u, settings.estimation_step, start)
    estimation = ident.orthogonal_projection(ys, us, settings.estimation_step, settings.initial, settings.p0,
                                             settings.gain_offset)
    batch = ident.least_squares(ys, us, settings.estimation_step)

    current = settings.current if settings.current is not None else float(np.max(np.abs(u)))
    block, curves = linear_block(system, settings.output, current, response.frequency_hz)
    block.update(_offset(response, curves, system, u, system.instances[refs[0][0]].unit_of(refs[0][1])))
    summary = finite(_summary(system, settings, refs, estimation, batch, len(ys), response, resonances, block))

    def write(folder: Path) -> None:
        band = response.band()
        np.savetxt(folder / "frequency_response.csv",
                   np.column_stack([band.frequency_hz, band.magnitude_db, band.phase_deg]), delimiter=",",
                   header="frequency_hz,magnitude_db,phase_deg", comments="", fmt="%.10g")
        np.savetxt(folder / "estimation_history.csv",
                   np.column_stack([np.arange(1, len(estimation.history) + 1), estimation.history]),
                   delimiter=",", header="k,a1,a2,b", comments="", fmt=["%d", "%.10g", "%.10g", "%.10g"])
        write_json(folder / "identified.json", summary)
        _bode(folder / "bode.png", response, curves, resonances, summary, title(system))
        _estimation_plot(folder / "estimation.png", ys, us, estimation.model, summary)
        _linear_plot(folder / "linear_vs_cosim.png", t, u, y, block, settings, summary)

    write_run(out, prepared, result, backend, extra=write)
    return summary


def _summary(system, settings, refs, estimation, batch, samples, response, resonances, block) -> dict:
    """``identified.json`` (the module docstring), before :func:`finite`."""
    return {
        "input": settings.input, "output": settings.output,
        "units": {"input": system.instances[refs[0][0]].unit_of(refs[0][1]),
                  "output": system.instances[refs[1][0]].unit_of(refs[1][1])},
        **_model_block(estimation.model),
        "least_squares": _model_block(batch),
        "estimation": {"step": settings.estimation_step, "start": settings.estimation_start, "samples": samples,
                       "method": f"orthogonal projection (eq 77-78, gain offset {settings.gain_offset:g}), "
                                 f"P(0) = {settings.p0:g} I on data scaled to unit peak",
                       "initial": list(settings.initial)},
        "pulse_test": {
            "band_db": settings.band_db, "band_end_hz": response.band_end_hz,
            "step_input": response.step_input,
            "integrating": response.integrating, "integrator_gain": response.integrator_gain,
            "resonances": [dataclasses.asdict(r) for r in resonances],
        },
        "linear_models": block,
    }


def _model_block(model: ident.DiscreteModel) -> dict:
    block = {"discrete": {"a1": model.a1, "a2": model.a2, "b": model.b, "step": model.h,
                          "form": "b z / (z^2 + a1 z + a2)"}}
    if not all(map(math.isfinite, (model.a1, model.a2, model.b))):
        block.update(natural_frequency_hz=None, damping_ratio=None, continuous=None,
                     note="the estimate is not finite")
        return block
    try:
        c = model.continuous()
    except ValueError as e:
        block.update(natural_frequency_hz=None, damping_ratio=None, continuous=None, note=str(e))
        return block
    block.update(natural_frequency_hz=c.natural_frequency_hz, damping_ratio=c.damping_ratio,
                 continuous={"numerator": list(c.numerator), "denominator": list(c.denominator)})
    return block


def _offset(response, curves: dict, system: System, u: np.ndarray, unit: str) -> dict:
    """The co-simulation's offset from the first linear model at the band's lowest frequency and,
    where it is larger than :data:`OFFSET_NOTE_DB`, the note that explains it (module docstring)."""
    band = response.band()
    if not curves or not len(band.frequency_hz):
        return {}
    model = next(iter(curves.values()))[int(np.argmax(response.trusted))]
    offset = float(band.magnitude_db[0] - 20 * np.log10(abs(model)))
    found = {"low_frequency_offset_db": offset, "low_frequency_hz": float(band.frequency_hz[0])}
    if not math.isfinite(offset) or abs(offset) <= OFFSET_NOTE_DB:
        return found
    parts = servo_parts(system)
    cylinder = system.instances[parts.names["cylinder"]].parameters
    start = sorted({cylinder.get("initial_pressure_A", 0.0), cylinder.get("initial_pressure_B", 0.0)})
    peak = float(np.max(np.abs(u)))
    shown = f"{peak * 1e3:.3g} mA" if unit == "A" else f"{peak:.3g} {unit}"
    found["offset_note"] = (f"The {'step' if response.step_input else 'pulse'} test is {offset:+.1f} dB off the "
                            f"linear models at {band.frequency_hz[0]:.3g} Hz: they are linearised about both chambers "
                            f"at Ps/2 = {parts.valve.supply_pressure / 2e6:.3g} MPa for a small signal; this run "
                            f"starts at {' and '.join(f'{p / 1e6:.3g}' for p in start)} MPa and its input peaks at "
                            f"{shown} (identify_report's docstring).")
    return found


def _bode(path, response, curves, resonances, summary, heading: str):
    fig = bode_figure(response, curves, resonances, summary, heading)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    pyplot().close(fig)


def bode_figure(response, curves, resonances, summary, heading: str):
    """``bode.png``'s figure: the pulse test's band, the linear models, the band's end, each
    resonance inside its axes, the note on the low-frequency offset beside them, beneath the legend."""
    fig, (mag, phase) = pyplot().subplots(2, 1, sharex=True, figsize=(9, 7), dpi=DPI)
    band = response.band()
    unit = f"{summary['units']['output']}/{summary['units']['input']}"
    test = "step test" if response.step_input else "pulse test"
    mag.semilogx(band.frequency_hz, band.magnitude_db, "k", linewidth=1.6, label=f"{test} (co-simulation)")
    phase.semilogx(band.frequency_hz, band.phase_deg, "k", linewidth=1.6)
    for (name, g), style in zip(curves.items(), ("--", "-.", ":")):
        f = response.frequency_hz
        mag.semilogx(f, 20 * np.log10(np.abs(g)), style, label=name)
        phase.semilogx(f, np.degrees(np.unwrap(np.angle(g))), style)
    low, high = mag.get_ylim()
    mag.set_ylim(low - 0.08 * (high - low), high + 0.1 * (high - low))  # room for the labels
    low, high = mag.get_ylim()
    if response.band_end_hz is not None:
        for ax in (mag, phase):
            ax.axvline(response.band_end_hz, color="0.6", linewidth=0.8)
        mag.annotate(f"band end {response.band_end_hz:.0f} Hz\n(input {summary['pulse_test']['band_db']:g} dB down)",
                     (response.band_end_hz, low), xytext=(-3, 3), textcoords="offset points", fontsize=7,
                     ha="right", va="bottom")
    for r in resonances:
        text = f"{r.frequency_hz:.1f} Hz" + (f", zeta {r.damping_ratio:.3f}" if r.damping_ratio is not None else "")
        mag.annotate(text, (r.frequency_hz, r.peak_db if not response.integrating else high), fontsize=7,
                     xytext=(4, 2) if not response.integrating else (4, -3), textcoords="offset points",
                     va="bottom" if not response.integrating else "top")
    mag.set_ylabel(f"magnitude [dB re 1 {unit}]")
    phase.set_ylabel("phase [deg]")
    phase.set_xlabel("frequency [Hz]")
    for ax in (mag, phase):
        ax.grid(True, which="both", alpha=0.3)
    mag.legend(**LEGEND_OUTSIDE)
    fig.suptitle(f"{summary['output']} / {summary['input']}: {test} and linear models\n{heading}", fontsize=9)
    fig.tight_layout()
    note = summary["linear_models"].get("offset_note")
    if note:  # beneath the legend, beside the data
        box = mag.get_position()
        fig.text(box.x1 + 0.012, box.y0, textwrap.fill(note, 44), fontsize=7, color="0.25", ha="left", va="bottom")
    keep_inside(fig)
    return fig


def keep_inside(fig) -> None:
    """Move every annotation of ``fig`` that sticks out of its axes back inside them (by its offset)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        for text in ax.texts:
            if getattr(text, "anncoords", None) != "offset points":
                continue
            extent = text.get_window_extent(renderer)
            dx = max(box.x0 - extent.x0, 0) + min(box.x1 - extent.x1, 0)
            dy = max(box.y0 - extent.y0, 0) + min(box.y1 - extent.y1, 0)
            if dx or dy:
                x, y = text.xyann
                text.xyann = (x + dx * 72 / fig.dpi, y + dy * 72 / fig.dpi)


def _active_until(t, y):
    """[s] the end of the part of the record where ``y`` moves (a pulse response dies out)."""
    moving = np.nonzero(np.abs(y) > 0.02 * np.max(np.abs(y)))[0]
    if not len(moving) or moving[-1] == len(y) - 1:
        return float(t[-1])
    return float(min(t[-1], max(t[0] + 0.05, t[0] + 1.3 * (t[moving[-1]] - t[0]))))


def _estimation_plot(path, ys, us, model, summary):
    plt = pyplot()
    h = model.h
    t = summary["estimation"]["start"] + h * np.arange(len(ys))
    unit = summary["units"]["output"]
    shown, scale = display(unit)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(t * 1e3, ys * scale, "k", linewidth=1.6, label=f"co-simulation, sampled every {h * 1e3:g} ms")
    ax.plot(t * 1e3, model.simulate(us) * scale, "--", label="estimated discrete model (eq 113)")
    if summary.get("continuous"):
        tf = signal.TransferFunction(summary["continuous"]["numerator"], summary["continuous"]["denominator"])
        tc = np.linspace(t[0], t[-1], 20 * len(t))
        _, yc, _ = signal.lsim(tf, np.interp(tc, t, us, right=us[-1]), tc - tc[0])
        ax.plot(tc * 1e3, yc * scale, ":", label="its continuous form (eq 116)")
    ax.set_xlim(t[0] * 1e3, _active_until(t, ys) * 1e3)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(f"{summary['output']} [{shown}]")
    ax.grid(True, alpha=0.3)
    ax.legend(**LEGEND_OUTSIDE)
    zeta = summary.get("damping_ratio")
    heading = f"Parameter estimation (Figure 70): f_n = {summary.get('natural_frequency_hz') or float('nan'):.1f} Hz"
    ax.set_title(heading + (f", zeta = {zeta:.3f}" if zeta is not None else ""), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def _linear_plot(path, t, u, y, linear_block, settings, summary):
    plt = pyplot()
    unit = summary["units"]["output"]
    shown, scale = display(unit)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(t * 1e3, y * scale, "k", linewidth=1.6, label="co-simulation")
    if "lumped_mass" in linear_block:
        tf = signal.TransferFunction(linear_block["lumped_mass"]["numerator"],
                                     linear_block["lumped_mass"]["denominator"])
        _, yl, _ = signal.lsim(tf, u, t - t[0])
        ax.plot(t * 1e3, yl * scale, "--", label=f"lumped-mass linear model at {linear_block['current'] * 1e3:g} mA")
    else:
        ax.text(0.5, 0.5, linear_block.get("note", ""), transform=ax.transAxes, ha="center", fontsize=8)
    ax.set_xlim(t[0] * 1e3, _active_until(t, y) * 1e3)
    ax.set_xlabel("time [ms]")
    ax.set_ylabel(f"{settings.output} [{shown}]")
    ax.grid(True, alpha=0.3)
    ax.legend(**LEGEND_OUTSIDE)
    ax.set_title(f"{settings.output} for the input {settings.input}: co-simulation and linear theory", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
