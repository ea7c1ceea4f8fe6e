"""``orchestrate line-study``: the thesis's line study (Chapter IV "Distributed Parameters Line
Modelling", Figures 18-26, Appendices B and C) with the exact laminar line as the reference.

A line alone, at rest, gets a flow of 50 times its area (50 in/s) into its inlet at t = 0; its
outlet is held at atmospheric pressure. Four answers, on one plot per quantity and in a table:

- the quasi-explicit FDM of eq 20-25 (:mod:`models.line.fdm`, in-process: the thesis's own model),
  with its difference order as Appendix B and swapped (Figures 21-22);
- the MOC line with steady friction and with unsteady friction, through the Line FMU;
- the exact laminar line (Bessel four-pole, inverted numerically: ``models.linear``).

For each: the dominant frequency and damping ratio of the inlet pressure's oscillation about its
final value (spectrum's peak; logarithmic decrement over three periods), and its RMS error
against the exact inlet pressure in % of the exact one's peak. The plot shows the inlet
pressure, the pressure at the middle of the line (the Line FMU's ``p_mid``) and the outlet flow;
pressures are gauge.

The exact inlet pressure jumps at ``t = 0`` by ``Z0 Q`` (``Z0 = rho c0/A``, the impedance the
line has at infinite frequency): the FFT inversion would give its first sample as the midpoint of
the jump (0.59 MPa of 1.18 MPa, the start-up spike of the figure before 2026-12) and smear the
next ones, so the jump is taken out of the transform, ``(Z_in(s) - Z0) Q/s``, and added back
as the step it is. The RMS errors against it changed with that first sample: the MOC with
unsteady friction 2.13 -> 1.29 %, with steady friction 14.79 -> 14.71 %, the FDM 13.58 -> 14.02 %
(the FDM's first sample is its state at rest, 0 Pa); frequencies and dampings are unchanged.

:meth:`Study.problems` says what cannot be run before anything is (each problem with the study's
fields it concerns, the likeliest cause first): the lines' own rules (the MOC needs one section's
friction ``R dx/2`` below ``Zc``), the inlet flow within the tool's range, each method's work
(:data:`MAX_STEPS` steps, :data:`MAX_FDM_VALUES` node values), the FDM's stability and
resolution (:data:`FDM_STEPS_PER_PERIOD`) and the exact line's (:data:`EXACT_SAMPLES_PER_PERIOD`).
The FDM (eq 20-21, flows then pressures) is stable, by von Neumann's analysis of its interior with
``C = c0 dt/dx`` and ``f = R dt A/rho``, while ``f < 2`` and ``C^2 < 2 (2 - f)``: its amplification
matrix has determinant ``1 - f`` and trace ``2 - f - C^2 sin^2``. Measured over 1000 steps, the
limit is sharp from 8 sections on (2 % beyond it the FDM grows, 2 % inside it stays bounded, with
``f`` from 0.04 to 1.8); with 4 sections it holds to 5 % beyond, with 2 to 20 %: their few nodes
lack the shortest wave, and the limit is on the safe side there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.constants import INCH

from ..core.errors import at_least, at_most
from ..core.results import LEGEND_OUTSIDE, pyplot
from ..core.strict_json import write_json
from ..core.units import MAX_MAGNITUDE
from .response import oscillation

MAX_STEPS = 500_000
"""The most steps the FDM or the MOC takes."""
MOC_STEPS_PER_SECOND = 5000
"""Roughly how fast the Line FMU with unsteady friction steps (16 sections), for the message."""
MAX_FDM_VALUES = 5_000_000
"""The most node values (steps times nodes) the FDM keeps of pressure and of flow: 40 MB each."""
FDM_STEPS_PER_PERIOD = 10
"""The FDM's step is at most this fraction of the line's period ``4L/c0``."""
EXACT_SAMPLES = 2**16
"""Samples of the exact line's inversion over four times the stop time."""
EXACT_SAMPLES_PER_PERIOD = 20
"""The fewest of them in a period of the line."""


def _count(n: int) -> str:
    return f"{n:,}".replace(",", " ")


@dataclass(frozen=True)
class Issue:
    """Why a study cannot be run: ``text``, about the study's ``fields``, the likeliest cause first."""

    fields: tuple[str, ...]
    text: str


@dataclass(frozen=True)
class Study:
    length: float = 200 * INCH
    diameter: float = 0.125 * INCH
    inlet_velocity: float = 50 * INCH
    sections: int = 16
    fdm_sections: int = 4
    fdm_step: float = 0.5e-3
    stop_time: float = 0.15

    def line(self, sections: int | None = None, friction: str = "steady"):
        """The MOC's line (``sections``: another count of the same line)."""
        from models import LineParameters

        return LineParameters(length=self.length, diameter=self.diameter, friction=friction,
                              sections=self.sections if sections is None else sections)

    def problems(self) -> list[Issue]:
        """Everything that keeps the study from running (module docstring), none if it can run."""
        found = [Issue((name,), "must be a finite number > 0") for name in ("length", "diameter", "inlet_velocity",
                                                                            "fdm_step", "stop_time")
                 if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0)]
        found += [Issue((name,), "must be at least 2") for name in ("sections", "fdm_sections") if getattr(self, name) < 2]
        if found:
            return found
        found = self._line_issues()
        for more in (self._moc_issues, self._fdm_issues, self._exact_issues):
            try:
                found += more()
            except ArithmeticError as e:  # a line so far from sound that its figures under- or overflow
                if not found:
                    found.append(Issue(("diameter", "length"), f"the study's arithmetic fails with this line "
                                                               f"({type(e).__name__}: {e})"))
                break
        return list(dict.fromkeys(found))

    def _line_issues(self) -> list[Issue]:
        from models.line import MAX_SECTIONS

        found = []
        for friction in ("steady", "unsteady"):
            for p in self.line(friction=friction).problems():
                if p.name == "sections" and self.line(MAX_SECTIONS, friction).problems():
                    found.append(Issue(("diameter", "length"), f"the MOC's line cannot run: {p.text}"))
                else:  # more sections would do: the option given (a narrower bore, a longer line) or those
                    fields = {"length": ("length",), "diameter": ("diameter",)}.get(p.name, ("sections", "diameter",
                                                                                            "length"))
                    found.append(Issue(fields, f"the MOC's line: {p}"))
        if not 1 <= self.fdm_sections <= MAX_SECTIONS:
            found.append(Issue(("fdm_sections",), f"the FDM's line: sections = {self.fdm_sections}: must be <= "
                                                  f"{MAX_SECTIONS}"))
        flow = self.inlet_velocity * self.line().area
        if flow > MAX_MAGNITUDE:
            widest = math.sqrt(4 * MAX_MAGNITUDE / (math.pi * self.inlet_velocity))
            found.append(Issue(("diameter",), f"the study's inlet flow of {self.inlet_velocity / INCH:g} in/s over "
                                              f"the bore, {flow:.3g} m3/s, is beyond the tool's range of "
                                              f"{MAX_MAGNITUDE:g}; a bore of at most {at_most(widest)} m"))
        return list(dict.fromkeys(found))

    def _moc_issues(self) -> list[Issue]:
        h, n = self.line().natural_step, self.sections
        steps, found = self.stop_time / h, []
        if steps > MAX_STEPS:
            took = steps / MOC_STEPS_PER_SECOND / 3600
            took = f"{took:.3g} h" if took >= 1 else f"{took * 60:.3g} min"
            found.append(Issue(("stop_time", "sections", "length"),
                               f"the MOC's {n} sections take a step of L/(N c0) = {h:.4g} s: the stop time "
                               f"{self.stop_time:g} s is {steps:.4g} steps, more than the {_count(MAX_STEPS)} the line "
                               f"study takes (roughly {took} at {MOC_STEPS_PER_SECOND} steps/s); a stop time of at "
                               f"most {at_most(MAX_STEPS * h)} s, or fewer sections"))
        if h > self.stop_time:
            found.append(Issue(("length", "stop_time", "sections"),
                               f"the MOC's step L/(N c0) = {h:.4g} s with {n} sections is longer than the stop time "
                               f"{self.stop_time:g} s: a line of at most {at_most(self.length * self.stop_time / h)} m, "
                               f"or a stop time of at least {at_least(h)} s"))
        return found

    def _fdm_issues(self) -> list[Issue]:
        line, m, dt = self.line(self.fdm_sections), self.fdm_sections, self.fdm_step
        c0, dx, period = line.wave_speed, self.length / m, 4 * self.length / line.wave_speed
        courant, f = c0 * dt / dx, line.resistance * dt * line.area / line.density
        a, b = (c0 / dx) ** 2, 2 * line.resistance * line.area / line.density
        stable = 8 / (b + math.sqrt(b * b + 16 * a))  # the root of a dt^2 + b dt = 4
        found = []
        if not courant**2 + 2 * f < 4:
            found.append(Issue(("fdm_step", "fdm_sections", "diameter", "length"),
                               f"the FDM is unstable at a step of {dt:g} s: (c0 dt/dx)^2 + 2 R dt A/rho = "
                               f"{courant**2 + 2 * f:.4g} must stay below 4 (c0 dt/dx = {courant:.3g}, R dt A/rho = "
                               f"{f:.3g}); a step of at most {at_most(stable)} s with {m} sections of this line"))
        if dt > period / FDM_STEPS_PER_PERIOD:
            found.append(Issue(("fdm_step", "length"),
                               f"the FDM's step of {dt:g} s does not resolve the line's period 4L/c0 = {period:.4g} s "
                               f"in {FDM_STEPS_PER_PERIOD} steps; a step of at most "
                               f"{at_most(period / FDM_STEPS_PER_PERIOD)} s"))
        steps = self.stop_time / dt
        if steps < 1:
            found.append(Issue(("fdm_step", "stop_time"), f"the FDM's step of {dt:g} s is longer than the stop time "
                                                          f"{self.stop_time:g} s: it would take no step"))
        elif steps > MAX_STEPS:
            found.append(Issue(("stop_time", "fdm_step"),
                               f"the stop time {self.stop_time:g} s at the FDM's step of {dt:g} s is {steps:.4g} "
                               f"steps, more than the {_count(MAX_STEPS)} the line study takes; a stop time of at most "
                               f"{at_most(MAX_STEPS * dt)} s or a step of at least {at_least(self.stop_time / MAX_STEPS)} s"))
        elif (steps + 1) * (m + 1) > MAX_FDM_VALUES:
            found.append(Issue(("fdm_sections", "stop_time", "fdm_step"),
                               f"the FDM's {m + 1} nodes over {steps:.4g} steps are {(steps + 1) * (m + 1):.4g} node "
                               f"values of pressure and of flow, more than the {_count(MAX_FDM_VALUES)} it keeps; fewer "
                               f"sections, a shorter stop time or a longer step"))
        return found

    def _exact_issues(self) -> list[Issue]:
        period = 4 * self.length / self.line().wave_speed
        longest = EXACT_SAMPLES * period / (4 * EXACT_SAMPLES_PER_PERIOD)
        if self.stop_time <= longest:
            return []
        return [Issue(("stop_time", "length"),
                      f"the exact line's inversion ({EXACT_SAMPLES} samples over four times the stop time) would "
                      f"leave fewer than {EXACT_SAMPLES_PER_PERIOD} in a period of the line (4L/c0 = {period:.4g} "
                      f"s): a stop time of at most {at_most(longest)} s")]


def run(study: Study, out: Path, fmu_dir: Path | None = None, backend: str = "fmu", say=print) -> dict:
    """Run the four methods, write ``line_study.json``, ``line_study.csv`` and ``line_study.png``.

    Raises
    ------
    ValueError
        If the study cannot be run (:meth:`Study.problems`, which the command reports by option).
    """
    from models.line.fdm import fdm_line

    issues = study.problems()
    if issues:
        raise ValueError("; ".join(f"{', '.join(i.fields)}: {i.text}" for i in issues))
    base = study.line()
    flow = study.inlet_velocity * base.area
    curves: dict[str, dict] = {}
    for order, label in (("qp", "FDM (Appendix B)"), ("pq", "FDM, order swapped")):
        t, p, q = fdm_line(study.line(study.fdm_sections), flow, 0.0, study.fdm_step, study.stop_time, order)
        curves[label] = {"t": t, "p_in": p[:, 0], "p_mid": p[:, p.shape[1] // 2], "q_out": q[:, -1]}
    for friction in ("steady", "unsteady"):
        curves[f"MOC, {friction} friction (FMU)"] = _moc(study, flow, friction, fmu_dir, backend, say)
    curves["exact laminar line"] = _exact(study, base, flow)
    return _write(Path(out), study, base, flow, curves)


def line_system(study: Study, flow: float, friction: str) -> dict:
    """The co-simulated study as a scenario mapping: a flow source into the line, its far end
    held at zero pressure."""
    return {
        "description": f"line study, {friction} friction",
        "stop_time": study.stop_time,
        "components": {
            "source": {"type": "FlowSource", "parameters": {"flow": flow}},
            "line": {"type": "Line", "parameters": {"length": study.length, "diameter": study.diameter,
                                                    "sections": study.sections, "friction": friction}},
            "end": {"type": "PressureSource", "parameters": {"pressure": 0}},
        },
        "connections": [["source.port", "line.a"], ["line.b", "end.port"]],
        "record": ["source.port.p", "line.p_mid", "end.port.q"],
    }


def _moc(study: Study, flow: float, friction: str, fmu_dir, backend: str, say) -> dict:
    """The Line FMU's response (method of characteristics) with ``friction``."""
    from ..core import runner

    system = runner.from_mapping(line_system(study, flow, friction), f"line study ({friction} friction)", fmu_dir,
                                 say=say)
    _, result = runner.simulate(system, backend)
    return {"t": result.time, "p_in": result["source.port.p"], "p_mid": result["line.p_mid"],
            "q_out": result["end.port.q"]}


def _exact(study: Study, base, flow: float) -> dict:
    """The exact laminar line (four-pole, numerically inverted Laplace transform), the inlet
    pressure's jump at ``t = 0`` taken out of the transform and added back (module docstring)."""
    from models import LineParameters
    from models.linear import four_pole, inverse_laplace

    half = LineParameters(length=study.length / 2, diameter=study.diameter, sections=study.sections)
    jump = base.density * base.wave_speed / base.area * flow  # Z_in(s) -> Z0 = rho c0/A as s -> infinity
    poles = {}

    def transfer(s, what):
        if poles.get("s") is None or not np.array_equal(poles["s"], s):  # the same grid for the three
            poles.update(s=s, full=four_pole(base, s, "laminar"), half=four_pole(half, s, "laminar"))
        t_full, t_half = poles["full"], poles["half"]
        z_in = -t_full[..., 0, 1] / t_full[..., 0, 0]  # p_b = 0: P_a = -T12/T11 Q_a
        if what == "p_in":
            return z_in * flow / s - jump / s
        if what == "q_out":
            return (t_full[..., 1, 0] * z_in + t_full[..., 1, 1]) * flow / s
        return (t_half[..., 0, 0] * z_in + t_half[..., 0, 1]) * flow / s

    exact = {}
    for what in ("p_in", "p_mid", "q_out"):
        t, y = inverse_laplace(lambda s, w=what: transfer(s, w), study.stop_time, EXACT_SAMPLES)
        keep = t <= study.stop_time
        exact["t"], exact[what] = t[keep], y[keep] + (jump if what == "p_in" else 0.0)
    return exact


def _write(work: Path, study: Study, base, flow: float, curves: dict) -> dict:
    """Each method's oscillation and error against the exact line, into the result files."""
    exact = curves["exact laminar line"]
    rows = []
    ref_peak = float(np.max(np.abs(exact["p_in"])))
    for label, c in curves.items():
        freq, zeta = oscillation(c["t"], c["p_in"])
        err = np.interp(c["t"], exact["t"], exact["p_in"]) - c["p_in"]
        rows.append({"method": label, "frequency_hz": freq, "damping_ratio": zeta,
                     "rms_error_percent": float(np.sqrt(np.mean(err**2)) / ref_peak * 100)})
    f_exact = rows[-1]["frequency_hz"]
    for row in rows:
        row["frequency_error_percent"] = (None if row["frequency_hz"] is None or not f_exact else
                                          (row["frequency_hz"] / f_exact - 1) * 100)
    data = {"study": {"length_m": study.length, "diameter_m": study.diameter, "inlet_flow_m3_s": flow,
                      "moc_sections": study.sections, "fdm_sections": study.fdm_sections, "fdm_step_s": study.fdm_step,
                      "stop_time_s": study.stop_time, "c0_over_4L_hz": base.wave_speed / (4 * study.length)},
            "methods": rows}
    work.mkdir(parents=True, exist_ok=True)
    for row in rows:  # strict JSON: an absent figure is null
        row.update({k: v if not isinstance(v, float) or math.isfinite(v) else None for k, v in row.items()})
    write_json(work / "line_study.json", data)
    with open(work / "line_study.csv", "w") as f:
        f.write("method,frequency_hz,damping_ratio,frequency_error_percent,rms_error_percent\n")
        for r in rows:
            f.write(",".join([r["method"]] + ["" if r[k] is None else f"{r[k]:.6g}" for k in
                                              ("frequency_hz", "damping_ratio", "frequency_error_percent",
                                               "rms_error_percent")]) + "\n")
    _plot(work / "line_study.png", curves, data)
    return data


def _plot(path: Path, curves: dict, data: dict) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 8.5))
    panels = (("p_in", "inlet pressure, gauge [MPa]", 1e-6), ("p_mid", "middle pressure, gauge [MPa]", 1e-6),
              ("q_out", "outlet flow [cm^3/s]", 1e6))
    for ax, (key, label, scale) in zip(axes, panels):
        for name, c in curves.items():
            if key in c:
                # the exact line dashed over the rest, the swapped FDM dotted over the FDM it nearly equals
                style = "k--" if name.startswith("exact") else ":" if "swapped" in name else "-"
                ax.plot(c["t"] * 1e3, c[key] * scale, style, linewidth=1.0, label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(**LEGEND_OUTSIDE)
    axes[-1].set_xlabel("time [ms]")
    s = data["study"]
    fig.suptitle(f"Line study: {s['length_m'] / INCH:g}-inch line, {s['diameter_m'] / INCH:g}-inch bore, "
                 f"inlet flow step, outlet open (thesis Figures 18-26)\nMOC {s['moc_sections']} sections, FDM "
                 f"{s['fdm_sections']} sections at {s['fdm_step_s'] * 1e3:g} ms", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def table(data: dict) -> str:
    lines = [f"{'method':34} {'freq [Hz]':>10} {'damping':>9} {'freq err [%]':>13} {'rms err [%]':>12}"]
    for r in data["methods"]:
        def cell(v, fmt):
            return "-" if v is None else format(v, fmt)
        lines.append(f"{r['method']:34} {cell(r['frequency_hz'], '10.2f')} {cell(r['damping_ratio'], '9.4f')} "
                     f"{cell(r['frequency_error_percent'], '13.2f')} {cell(r['rms_error_percent'], '12.2f')}")
    return "\n".join(lines)
