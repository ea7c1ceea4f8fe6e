"""``orchestrate line-study``: the thesis's line study (Chapter IV "Distributed Parameters Line
Modelling", Figures 18-26, Appendices B and C) with the exact laminar line as the reference.

A line alone, at rest, gets a flow of 50 times its area (50 in/s) into its inlet at t = 0; its
outlet is held at atmospheric pressure. Four answers, on one plot per quantity and in a table:

- the quasi-explicit FDM of eq 20-25 (:mod:`models.fdm`, in-process: the thesis's own model),
  with its difference order as Appendix B and swapped (Figures 21-22);
- the MOC line with steady friction and with unsteady friction, through the Line FMU;
- the exact laminar line (Bessel four-pole, inverted numerically: ``models.linear``).

For each: the dominant frequency and damping ratio of the inlet pressure's oscillation about its
final value (spectrum's peak; logarithmic decrement over three periods), and its RMS error
against the exact inlet pressure in % of the exact one's peak. The plot shows the inlet
pressure, the pressure at the middle of the line (the Line FMU's ``p_mid``) and the outlet flow;
pressures are gauge.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.constants import INCH

from .response import oscillation
from ..core.results import LEGEND_OUTSIDE, pyplot



@dataclass(frozen=True)
class Study:
    length: float = 200 * INCH
    diameter: float = 0.125 * INCH
    inlet_velocity: float = 50 * INCH
    sections: int = 16
    fdm_sections: int = 4
    fdm_step: float = 0.5e-3
    stop_time: float = 0.15


def run(study: Study, out: Path, fmu_dir: Path | None = None, backend: str = "fmu", say=print) -> dict:
    """Run the four methods, write ``line_study.json``, ``line_study.csv`` and ``line_study.png``."""
    from models import LineParameters
    from models.fdm import fdm_line

    base = LineParameters(length=study.length, diameter=study.diameter, sections=study.sections)
    flow = study.inlet_velocity * base.area
    curves: dict[str, dict] = {}
    for order, label in (("qp", "FDM (Appendix B)"), ("pq", "FDM, order swapped")):
        fdm = LineParameters(length=study.length, diameter=study.diameter, sections=study.fdm_sections)
        t, p, q = fdm_line(fdm, flow, 0.0, study.fdm_step, study.stop_time, order)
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
    """The exact laminar line (four-pole, numerically inverted Laplace transform)."""
    from models import LineParameters
    from models.linear import four_pole, inverse_laplace

    def transfer(s, what):
        t_full = four_pole(base, s, "laminar")
        z_in = -t_full[..., 0, 1] / t_full[..., 0, 0]  # p_b = 0: P_a = -T12/T11 Q_a
        if what == "p_in":
            return z_in * flow / s
        if what == "q_out":
            return (t_full[..., 1, 0] * z_in + t_full[..., 1, 1]) * flow / s
        half = LineParameters(length=study.length / 2, diameter=study.diameter, sections=study.sections)
        t_half = four_pole(half, s, "laminar")
        return (t_half[..., 0, 0] * z_in + t_half[..., 0, 1]) * flow / s

    exact = {}
    for what in ("p_in", "p_mid", "q_out"):
        t, y = inverse_laplace(lambda s, w=what: transfer(s, w), study.stop_time, 2**16)
        keep = t <= study.stop_time
        exact["t"], exact[what] = t[keep], y[keep]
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
    (work / "line_study.json").write_text(json.dumps(data, indent=2) + "\n")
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
