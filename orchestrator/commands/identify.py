"""``orchestrate identify SCENARIO``: run a scenario, pulse-test it, estimate a second-order model and
compare the linear models (:mod:`orchestrator.analyses.identify_report`).

The options are checked in two rounds, each with every problem at once and before anything is
simulated: on their own (:func:`settings`: finite numbers in their ranges), then against the
scenario (:func:`check`): the variables (the output another signal than the input), the
estimation's samples (:data:`MIN_SAMPLES` to :data:`MAX_ESTIMATION_SAMPLES`, from the start time
on, at least half the record's sampling interval apart), ``--fmax`` from the record's frequency
resolution ``1/(stop - start)`` to its Nyquist frequency, the Fourier integrals' work
(:data:`MAX_FOURIER_PAIRS`) and the operating current within the valve's rated current. The
record's sampling comes from a set-up of the system in-process (the same models, a few
milliseconds, no FMU), which also refuses a run longer than ``max_steps`` at once.
"""

from __future__ import annotations

import math
from pathlib import Path

from ..analyses import INPUT, OUTPUT
from ..core.errors import at_least
from . import (add_backend, add_scenario_arguments, claim, commit, load_system, out_folder, problem, progress,
               quantities, refuse)

NAME = "identify"
HELP = "run a scenario, pulse-test it, estimate a second-order model and compare the linear models"
ORDER = 20

MIN_SAMPLES = 10
"""The fewest samples the estimation takes."""
MAX_ESTIMATION_SAMPLES = 100_000
"""The most samples the estimation takes (its recursion runs at about 40 000 samples/s)."""
SAMPLES_PER_SECOND = 40_000
MAX_FOURIER_PAIRS = 2e8
"""The most (frequency, sample) pairs of the pulse test's Fourier integrals (about 7e6 a second;
the 1 s pulse test has 1.75e7)."""
PAIRS_PER_SECOND = 7e6


def add_arguments(p) -> None:
    # the ranges are system_identification's (BAND_DB_RANGE, P0_RANGE, EXACT_P0_RANGE, MAX_INITIAL_A), written
    # out so that the parser does not import scipy (tests/test_analysis_options.py checks that they agree)
    add_scenario_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-identify)")
    p.add_argument("--input", default=INPUT, help=f"input variable (default: {INPUT})")
    p.add_argument("--output", default=OUTPUT, help=f"output variable, another than the input (default: {OUTPUT})")
    p.add_argument("--band-db", type=float, default=20.0,
                   help="trust the response where the input's spectrum is within this many dB of its value at "
                        "zero frequency, from 3 to 40 (default: 20)")
    p.add_argument("--fmax", default=None, help="top of the frequency grid, e.g. '500 Hz', at most the record's "
                                                "Nyquist frequency (default: 1 kHz or a quarter of the sampling rate)")
    p.add_argument("--estimation-step", default="1 ms", help="sampling step of the estimation, at least half the "
                                                             "record's sampling interval (default: 1 ms)")
    p.add_argument("--estimation-start", default="0 s", help="where the estimation data begin (default: 0 s)")
    p.add_argument("--current", default=None,
                   help="operating current of the linear models, e.g. '10 mA', within the valve's rated current "
                        "(default: the input's peak)")
    p.add_argument("--initial", default="-2,0.93,0", metavar="A1,A2,B",
                   help="initial estimate of the orthogonal projection, e.g. --initial=-2,0.93,0 (the default; "
                        "b in SI; |a1|, |a2| at most 10)")
    p.add_argument("--p0", type=float, default=1e6,
                   help="P(0) = P0 * I for the data scaled to unit peak, from 1000 to 1e+14 where the estimate is "
                        "sound (default: 1e6); with --exact-projection it cancels out, from 1e-100 to 1e+100 (the "
                        "thesis: 1)")
    p.add_argument("--exact-projection", action="store_true",
                   help="divide by phi'P phi as the thesis's program does, not 1 + phi'P phi as eq 77-78")
    add_backend(p)


def _estimator_problems(args) -> tuple[list, tuple]:
    """``--band-db``, ``--p0`` and ``--initial`` in the ranges of
    :mod:`orchestrator.analyses.system_identification`; the initial estimate."""
    from ..analyses.system_identification import BAND_DB_RANGE, EXACT_P0_RANGE, MAX_INITIAL_A, P0_RANGE

    problems = []
    low, high = BAND_DB_RANGE
    if not low <= args.band_db <= high:
        problems.append(problem("--band-db", args.band_db, f"must be from {low:g} dB (the input's half-power "
                                                           f"bandwidth) to {high:g} dB (the input's spectrum at 1 % "
                                                           f"of its value at zero frequency: dividing by less "
                                                           f"amplifies the record's errors more than a hundredfold)"))
    low, high = EXACT_P0_RANGE if args.exact_projection else P0_RANGE
    if not low <= args.p0 <= high:
        why = ("the exact projection's estimate does not depend on it; beyond, P(0)^2 leaves the floating-point range"
               if args.exact_projection else
               "below, the initial estimate outweighs the data (the thesis's 1 puts the 10-inch pulse test's damping "
               "50 % off the batch least squares); above, P loses its precision (1e16: no estimate)")
        problems.append(problem("--p0", args.p0, f"must be from {low:g} to {high:g}: {why}"))
    try:
        initial = tuple(float(v) for v in args.initial.split(","))
        if len(initial) != 3 or not all(map(math.isfinite, initial)):
            raise ValueError
    except ValueError:
        problems.append(problem("--initial", args.initial, "expected three finite numbers A1,A2,B"))
        return problems, ()
    if max(abs(initial[0]), abs(initial[1])) > MAX_INITIAL_A:
        problems.append(problem("--initial", args.initial, f"|a1| and |a2| must be at most {MAX_INITIAL_A:g} (a "
                                                           f"discrete model's a1 = -(z1 + z2), a2 = z1 z2: poles "
                                                           f"further than about 3 from the origin are no guess of "
                                                           f"a sampled physical system)"))
    return problems, initial


def settings(args):
    """The :class:`~orchestrator.analyses.identify_report.Settings` of the command line, every problem at once."""
    from ..analyses.identify_report import Settings

    from ..core.errors import ScenarioError

    problems, initial = _estimator_problems(args)
    try:
        q = quantities(args, {"--fmax": "Hz", "--estimation-step": "s", "--estimation-start": "s", "--current": "A"})
    except ScenarioError as e:  # with the estimator's problems, all at once
        refuse(list(e.problems) + problems)
    if not q["--estimation-step"] > 0:
        problems.append(problem("--estimation-step", args.estimation_step, "must be > 0"))
    if q["--fmax"] is not None and not q["--fmax"] > 0:
        problems.append(problem("--fmax", args.fmax, "must be > 0"))
    refuse(problems)
    return Settings(input=args.input, output=args.output, band_db=args.band_db, f_max=q["--fmax"],
                    estimation_step=q["--estimation-step"], estimation_start=q["--estimation-start"],
                    current=q["--current"], initial=initial, p0=args.p0,
                    gain_offset=0.0 if args.exact_projection else 1.0)


def _duration(seconds: float) -> str:
    """``seconds`` in s, min or h, three digits."""
    return (f"{seconds:.3g} s" if seconds < 60 else f"{seconds / 60:.3g} min" if seconds < 3600 else
            f"{seconds / 3600:.3g} h")


def _sample_problems(system, settings) -> list:
    """The estimation's start within the run, and from :data:`MIN_SAMPLES` to
    :data:`MAX_ESTIMATION_SAMPLES` samples."""
    start, h, stop = settings.estimation_start, settings.estimation_step, system.stop_time
    if not system.start_time <= start < stop:
        return [problem("--estimation-start", f"{start:g} s", f"must be from the start time {system.start_time:g} s "
                                                              f"to before the stop time {stop:g} s")]
    samples = (stop - start) / h + 1
    if samples < MIN_SAMPLES:
        return [problem("--estimation-step", f"{h:g} s", f"leaves {max(math.floor(samples + 1e-9), 0)} samples "
                                                         f"between {start:g} s and the stop time {stop:g} s; the "
                                                         f"estimation needs at least {MIN_SAMPLES}")]
    if samples > MAX_ESTIMATION_SAMPLES:
        took = _duration(samples / SAMPLES_PER_SECOND)
        most = f"{MAX_ESTIMATION_SAMPLES:,}".replace(",", " ")
        return [problem("--estimation-step", f"{h:g} s",
                        f"{stop - start:g} s from {start:g} s at {h:g} s is {samples:.6g} samples, more than the "
                        f"{most} the estimation takes (roughly {took} at {SAMPLES_PER_SECOND} samples/s); use a "
                        f"step of at least {at_least((stop - start) / (MAX_ESTIMATION_SAMPLES - 1))} s or a later "
                        f"--estimation-start")]
    return []


def _current_problems(system, settings) -> list:
    """The operating current within the valve's rated current (the linear models clip it there)."""
    from ..analyses.linear_models import NotAServoSystem, servo_parts

    if settings.current is None:
        return []
    try:
        valve = servo_parts(system).valve
    except NotAServoSystem:
        return []
    if abs(settings.current) <= valve.rated_current:
        return []
    rated = valve.rated_current * 1e3
    return [problem("--current", f"{settings.current:g} A", f"beyond the valve's rated current {rated:g} mA, where its "
                                                            f"spool stops: the linear models take an operating current "
                                                            f"from {-rated:g} mA to {rated:g} mA")]


def _record_problems(system, settings) -> list:
    """``--fmax``, the estimation step and the Fourier integrals' work against the record the run
    will make, its sampling from a set-up of the system in-process (the same models, no FMU)."""
    from ..core import runner
    from ..core.errors import Problem, ScenarioError
    from ..core.master import prepare

    try:
        prepared = prepare(system, runner.backend("in-process"))
    except ScenarioError as e:  # the run would refuse it too (max_steps, a parameter): say it now
        return list(e.problems)
    prepared.close()
    interval, rows = prepared.step * prepared.output_every, prepared.rows
    nyquist, span, problems = 0.5 / interval, system.stop_time - system.start_time, []
    if settings.f_max is not None and not 1 / span <= settings.f_max <= nyquist:
        problems.append(problem("--fmax", f"{settings.f_max:g} Hz",
                                f"must be from {1 / span:.4g} Hz (1 over the record's length of {span:g} s) to "
                                f"{nyquist:.6g} Hz (the Nyquist frequency of the record, sampled every "
                                f"{interval:.6g} s)"))
    if settings.estimation_step < interval / 2 * (1 - 1e-9):
        problems.append(problem("--estimation-step", f"{settings.estimation_step:g} s",
                                f"less than half the record's sampling interval of {interval:.6g} s: most of its "
                                f"samples would be the record's interpolated; use at least {at_least(interval / 2)} s"))
    pairs = rows * settings.points
    if pairs > MAX_FOURIER_PAIRS:
        took = _duration(pairs / PAIRS_PER_SECOND)
        problems.append(Problem(system.scenario.stop_time.where,
                                f"stop_time = {system.stop_time:g} s records {rows} samples (every {interval:.6g} s): "
                                f"with the pulse test's {settings.points} frequencies that is {pairs:.4g} terms of "
                                f"its Fourier integrals, more than {MAX_FOURIER_PAIRS:g} (roughly {took} at "
                                f"{PAIRS_PER_SECOND:g}/s); record fewer samples with output_interval, or shorten "
                                f"the run"))
    return problems


def check(system, settings) -> None:
    """Refuse ``settings`` that do not suit ``system`` (module docstring), every problem at once."""
    from ..analyses.identify_report import variable_problems

    problems = variable_problems(system, settings)[0]
    problems += _sample_problems(system, settings) + _current_problems(system, settings)
    named = {p.where.source for p in problems}
    refuse(problems + [p for p in _record_problems(system, settings) if p.where.source not in named])


def run(args) -> int:
    from ..analyses.identify_report import identify

    chosen = settings(args)
    out = out_folder(args, "-identify")
    folder = claim(out, "identify")
    system = load_system(args)
    check(system, chosen)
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
