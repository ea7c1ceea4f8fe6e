"""``orchestrate identify SCENARIO``: run a scenario, pulse-test it, estimate a second-order model and
compare the linear models (:mod:`orchestrator.analyses.identify_report`)."""

from __future__ import annotations

from pathlib import Path

from ..analyses import INPUT, OUTPUT
from . import (add_backend, add_scenario_arguments, claim, commit, load_system, out_folder, problem, progress,
               quantities, refuse, say)

NAME = "identify"
HELP = "run a scenario, pulse-test it, estimate a second-order model and compare the linear models"
ORDER = 20


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-identify)")
    p.add_argument("--input", default=INPUT, help=f"input variable (default: {INPUT})")
    p.add_argument("--output", default=OUTPUT, help=f"output variable (default: {OUTPUT})")
    p.add_argument("--band-db", type=float, default=20.0,
                   help="trust the response where the input's spectrum is within this many dB of its value at "
                        "zero frequency (default: 20)")
    p.add_argument("--fmax", default=None, help="top of the frequency grid, e.g. '500 Hz' (default: 1 kHz)")
    p.add_argument("--estimation-step", default="1 ms", help="sampling step of the estimation (default: 1 ms)")
    p.add_argument("--estimation-start", default="0 s", help="where the estimation data begin (default: 0 s)")
    p.add_argument("--current", default=None,
                   help="operating current of the linear models, e.g. '10 mA' (default: the input's peak)")
    p.add_argument("--initial", default="-2,0.93,0", metavar="A1,A2,B",
                   help="initial estimate of the orthogonal projection, e.g. --initial=-2,0.93,0 (the default; "
                        "b in SI)")
    p.add_argument("--p0", type=float, default=1e6, help="P(0) = P0 * I for the data scaled to unit peak "
                                                         "(default: 1e6; the thesis: 1)")
    p.add_argument("--exact-projection", action="store_true",
                   help="divide by phi'P phi as the thesis's program does, not 1 + phi'P phi as eq 77-78")
    add_backend(p)


def settings(args):
    """The :class:`~orchestrator.analyses.identify_report.Settings` of the command line, every problem at once."""
    from ..analyses.identify_report import Settings

    q = quantities(args, {"--fmax": "Hz", "--estimation-step": "s", "--estimation-start": "s", "--current": "A"})
    problems = []
    if q["--estimation-step"] is not None and not q["--estimation-step"] > 0:
        problems.append(problem("--estimation-step", args.estimation_step, "must be > 0"))
    if q["--fmax"] is not None and not q["--fmax"] > 0:
        problems.append(problem("--fmax", args.fmax, "must be > 0"))
    if not args.band_db > 0:
        problems.append(problem("--band-db", args.band_db, "must be > 0"))
    if not args.p0 > 0:
        problems.append(problem("--p0", args.p0, "must be > 0"))
    try:
        initial = tuple(float(v) for v in args.initial.split(","))
        if len(initial) != 3:
            raise ValueError
    except ValueError:
        problems.append(problem("--initial", args.initial, "expected three numbers A1,A2,B"))
        initial = ()
    refuse(problems)
    return Settings(input=args.input, output=args.output, band_db=args.band_db, f_max=q["--fmax"],
                    estimation_step=q["--estimation-step"], estimation_start=q["--estimation-start"],
                    current=q["--current"], initial=initial, p0=args.p0,
                    gain_offset=0.0 if args.exact_projection else 1.0)


def run(args) -> int:
    from ..analyses.identify_report import identify

    chosen = settings(args)
    out = out_folder(args, "-identify")
    folder = claim(out, "identify")
    system = load_system(args)
    summary = identify(system, chosen, folder.path, args.backend, progress())
    out = commit(folder, out)
    band = summary["pulse_test"]["band_end_hz"]
    print(f"{args.scenario}: {summary['output']} / {summary['input']}: trusted band up to "
          f"{f'{band:.0f} Hz' if band is not None else 'the top of the grid'}")
    for r in summary["pulse_test"]["resonances"]:
        zeta = f", damping {r['damping_ratio']:.3f}" if r["damping_ratio"] is not None else ""
        print(f"  resonance at {r['frequency_hz']:.1f} Hz{zeta}")
    if summary.get("natural_frequency_hz"):
        print(f"  estimated model: natural frequency {summary['natural_frequency_hz']:.1f} Hz, damping "
              f"{summary['damping_ratio']:.3f}")
    lumped = summary["linear_models"].get("lumped_mass")
    if lumped:
        print(f"  lumped-mass linear model at {summary['linear_models']['current'] * 1e3:g} mA: "
              f"{lumped['natural_frequency_hz']:.1f} Hz, damping {lumped['damping_ratio']:.3f}")
    print(f"results: {out}/ (frequency_response.csv, identified.json, bode.png, estimation.png, "
          f"linear_vs_cosim.png, results.csv, run.json, plot.png)")
    return 0
