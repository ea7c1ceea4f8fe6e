"""``orchestrate line-study``: the thesis's line study, FDM, MOC and the exact laminar line
(:mod:`orchestrator.analyses.line_study_report`)."""

from __future__ import annotations

from pathlib import Path

from . import add_backend, add_fmu_dir, claim, commit, option_value, problem, quantities, refuse, say

NAME = "line-study"
HELP = ("the thesis's line study: FDM, MOC (Line FMU, steady and unsteady friction) and the exact laminar line, "
        "flow step into an open line")
ORDER = 70


def add_arguments(p) -> None:
    p.add_argument("--length", default="200 in", help="line length (default: 200 in, the thesis's)")
    p.add_argument("--diameter", default="0.125 in", help="inner diameter (default: 0.125 in, Appendices B-C)")
    p.add_argument("--sections", type=int, default=16, help="MOC sections (default: 16)")
    p.add_argument("--fdm-sections", type=int, default=4, help="FDM sections (default: 4, the thesis's)")
    p.add_argument("--fdm-step", default="0.5 ms", help="FDM time step (default: 0.5 ms, Appendix B)")
    p.add_argument("--stop-time", default="0.15 s", help="duration (default: 0.15 s, Appendix B)")
    add_fmu_dir(p)
    p.add_argument("--out", type=Path, default=Path("results/line-study"), help="result folder")
    add_backend(p)


def study(args):
    """The :class:`~orchestrator.analyses.line_study_report.Study` of the options, every problem at once."""
    from ..analyses.line_study_report import Study
    from ..core.errors import ScenarioError

    try:
        values = quantities(args, {"--length": "m", "--diameter": "m", "--fdm-step": "s", "--stop-time": "s"})
        problems = [problem(option, option_value(args, option), "must be > 0")
                    for option, value in values.items() if not value > 0]
    except ScenarioError as e:  # with the section counts' problems below, all at once
        values, problems = {}, list(e.problems)
    for option in ("--sections", "--fdm-sections"):
        if option_value(args, option) < 2:
            problems.append(problem(option, option_value(args, option), "must be at least 2"))
    refuse(problems)
    return Study(length=values["--length"], diameter=values["--diameter"], sections=args.sections,
                 fdm_sections=args.fdm_sections, fdm_step=values["--fdm-step"], stop_time=values["--stop-time"])


def run(args) -> int:
    from models.constants import INCH

    from ..analyses import line_study_report

    chosen = study(args)
    out = args.out
    folder = claim(out, "line-study")
    data = line_study_report.run(chosen, folder.path, args.fmu_dir, args.backend, say=say)
    out = commit(folder, out)
    print(f"line study: {chosen.length / INCH:g}-inch line, {chosen.diameter / INCH:g}-inch bore, c0/(4L) = "
          f"{data['study']['c0_over_4L_hz']:.2f} Hz; the inlet pressure's oscillation:")
    print(line_study_report.table(data))
    print(f"results: {out}/ (line_study.png, line_study.csv, line_study.json)")
    return 0
