"""One point of ``orchestrate sweep`` (:mod:`orchestrator.analyses.grid_sweep`): its run on a worker
and its figures (steady value, first peak, the pulse test's resonance, the linear theory's)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np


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
        record.update(summarise(system, result, input_ref, output_ref))
        record["steps"] = result.n_steps
    except Exception as e:  # noqa: BLE001 - a failed point is recorded, the sweep goes on
        record["status"] = "failed"
        record["error"] = " | ".join(str(e).splitlines())
    record["wall_time_s"] = round(time.perf_counter() - started, 3)
    return record


def summarise(system, result, input_ref: str, output_ref: str) -> dict:
    """Figures of one run: steady value, first peak and overshoot for a step-like input; the
    strongest pulse-test resonance for a pulse; the linear theory's figures at the point; and the
    frequency responses in the pulse test's band (``curves``, for the figures only)."""
    from . import system_identification as identification

    t, u, y = result.time, result[input_ref], result[output_ref]
    figures = {}
    peak_u = float(np.max(np.abs(u)))
    if peak_u == 0 or not np.any(y):
        return figures
    response = identification.pulse_test(t, u, y)  # a step input is a step test
    resonances = response.resonances()
    if resonances:  # the lowest is the hydraulic mode; the lines' own modes lie above it
        first = min(resonances, key=lambda r: r.frequency_hz)
        figures["identified_frequency_hz"] = first.frequency_hz
        figures["identified_damping_ratio"] = first.damping_ratio
    if abs(u[-1]) > 1e-6 * peak_u:  # a step-like input: its steady output and first peak
        figures.update(_step_figures(t, y))
    band = response.band()
    figures["curves"] = {"frequency_hz": band.frequency_hz, "magnitude_db": band.magnitude_db,
                         "phase_deg": band.phase_deg}
    figures.update(_linear_figures(system, peak_u, output_ref, figures["curves"]))
    return figures


def _step_figures(t: np.ndarray, y: np.ndarray) -> dict:
    """Steady value, response delay, first-peak time and overshoot of a step response."""
    tail = y[-max(1, len(y) // 20):]
    steady = float(np.mean(tail))
    figures = {"steady_output": steady}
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
    return figures


def _linear_figures(system, current: float, output_ref: str, curves: dict) -> dict:
    """The lumped-mass theory's natural frequency and damping at ``current``, the laminar network's
    resonance (peak and half-power damping); the network's curve beside the pulse test's in
    ``curves`` where the output is the piston's velocity or position."""
    from . import system_identification as identification
    from .linear_models import NotAServoSystem, servo_parts

    try:
        parts = servo_parts(system)
        lumped = parts.lumped_mass(current)
    except (NotAServoSystem, ValueError):
        return {}
    figures = {"linear_natural_frequency_hz": lumped.natural_frequency_hz,
               "linear_damping_ratio": lumped.damping_ratio}
    f = np.linspace(1.0, 3 * lumped.natural_frequency_hz, 3000)
    g = parts.network(current, f, "laminar")
    network = identification.FrequencyResponse(f, g, np.zeros(len(f)), np.ones(len(f), bool), None, False)
    peaks = network.resonances()  # as the pulse test's: the lowest peak at least 3 dB prominent
    if peaks:
        first = min(peaks, key=lambda r: r.frequency_hz)
        figures["network_peak_frequency_hz"] = first.frequency_hz
        if first.damping_ratio is not None:
            figures["network_damping_ratio"] = first.damping_ratio
    variable = output_ref.partition(".")[2] if output_ref.partition(".")[0] == parts.names["cylinder"] else ""
    if variable in ("v", "x") and len(curves["frequency_hz"]):
        fc = curves["frequency_hz"]
        gc = parts.network(current, fc, "laminar") / (1.0 if variable == "v" else 2j * np.pi * fc)
        curves["network_magnitude_db"] = 20 * np.log10(np.abs(gc))
        curves["network_phase_deg"] = np.degrees(np.unwrap(np.angle(gc)))
    return figures
