"""``orchestrate line-study``: the thesis's line study, FDM, MOC and the exact laminar line
(:mod:`orchestrator.analyses.line_study_report`).

Every problem names an option the user gave: the study's own checks
(:meth:`~orchestrator.analyses.line_study_report.Study.problems`) say which of its values a problem
concerns, the likeliest cause first, and the message goes to the first of them that was given on
the command line (to the first of them if none was).
"""

from __future__ import annotations

from pathlib import Path

from . import add_backend, add_fmu_dir, claim, commit, option_value, problem, quantities, refuse, say

NAME = "line-study"
HELP = ("the thesis's line study: FDM, MOC (Line FMU, steady and unsteady friction) and the exact laminar line, "
        "flow step into an open line")
ORDER = 70

DEFAULTS = {"--length": "200 in", "--diameter": "0.125 in", "--sections": 16, "--fdm-sections": 4,
            "--fdm-step": "0.5 ms", "--stop-time": "0.15 s"}
OPTIONS = {"length": "--length", "diameter": "--diameter", "sections": "--sections", "fdm_sections": "--fdm-sections",
           "fdm_step": "--fdm-step", "stop_time": "--stop-time"}
"""The option of each field of :class:`~orchestrator.analyses.line_study_report.Study`."""


def add_arguments(p) -> None:
    p.add_argument("--length", default=DEFAULTS["--length"], help="line length (default: 200 in, the thesis's)")
    p.add_argument("--diameter", default=DEFAULTS["--diameter"],
                   help="inner diameter (default: 0.125 in, Appendices B-C)")
    p.add_argument("--sections", type=int, default=DEFAULTS["--sections"],
                   help="MOC sections, 2 to 10000 (default: 16)")
    p.add_argument("--fdm-sections", type=int, default=DEFAULTS["--fdm-sections"],
                   help="FDM sections, 2 to 10000 (default: 4, the thesis's)")
    p.add_argument("--fdm-step", default=DEFAULTS["--fdm-step"],
                   help="FDM time step, within the FDM's stability and at most a tenth of the line's period 4L/c0 "
                        "(default: 0.5 ms, Appendix B)")
    p.add_argument("--stop-time", default=DEFAULTS["--stop-time"],
                   help="duration, at most 500 000 steps of the FDM and of the MOC (default: 0.15 s, Appendix B)")
    add_fmu_dir(p)
    p.add_argument("--out", type=Path, default=Path("results/line-study"), help="result folder")
    add_backend(p)


def blamed(args, fields: tuple[str, ...]) -> str:
    """The option a problem about the study's ``fields`` is reported at: the first of them the
    command line gave, else the first."""
    options = [OPTIONS[f] for f in fields if f in OPTIONS]
    given = [o for o in options if option_value(args, o) != DEFAULTS[o]]
    return (given or options or ["--length"])[0]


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
    chosen = Study(length=values["--length"], diameter=values["--diameter"], sections=args.sections,
                   fdm_sections=args.fdm_sections, fdm_step=values["--fdm-step"], stop_time=values["--stop-time"])
    found = {}
    for issue in chosen.problems():
        option = blamed(args, issue.fields)
        found.setdefault((option, issue.text), problem(option, option_value(args, option), issue.text))
    refuse(list(found.values()))
    return chosen


def _located(args, error):
    """A problem of the study's own scenario (the MOC's, which the user never wrote) at the option
    it comes from, ``components.line.parameters.length`` at ``--length``."""
    from ..core.errors import ScenarioError

    problems = []
    for p in error.problems:
        field = p.where.path.rpartition(".")[2]
        option = blamed(args, (field,) if field in OPTIONS else ("length", "diameter"))
        problems.append(problem(option, option_value(args, option), f"the MOC's scenario rejects it: {p.message}"))
    return ScenarioError(problems)


def run(args) -> int:
    from models.constants import INCH

    from ..analyses import line_study_report
    from ..core.errors import ScenarioError

    chosen = study(args)
    out = args.out
    folder = claim(out, "line-study")
    try:
        data = line_study_report.run(chosen, folder.path, args.fmu_dir, args.backend, say=say)
    except ScenarioError as e:
        if not all(p.where.source.startswith("line study") for p in e.problems):
            raise
        raise _located(args, e) from None
    out = commit(folder, out)
    print(f"line study: {chosen.length / INCH:g}-inch line, {chosen.diameter / INCH:g}-inch bore, c0/(4L) = "
          f"{data['study']['c0_over_4L_hz']:.2f} Hz; the inlet pressure's oscillation:")
    print(line_study_report.table(data))
    print(f"results: {out}/ (line_study.png, line_study.csv, line_study.json)")
    return 0
