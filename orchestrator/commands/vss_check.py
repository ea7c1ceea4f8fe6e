"""``orchestrate vss-check SCENARIO --model identified.json | --plant NUM/DEN``: the existence
conditions of a VSS controller's sliding plane (eq 89-90) against a plant model, and its phase
portrait (:mod:`orchestrator.analyses.vss_report`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from . import add_backend, add_scenario_arguments, claim, commit, load_system, out_folder, problem, refuse, say

NAME = "vss-check"
HELP = ("check the existence conditions of a VSS controller's sliding plane (eq 89-90) against a plant model, and "
        "plot its phase portrait")
ORDER = 60


def add_arguments(p) -> None:
    add_scenario_arguments(p)
    p.add_argument("--controller", default=None, help="the VSS instance (default: the scenario's only controller)")
    model = p.add_mutually_exclusive_group()
    model.add_argument("--model", type=Path, default=None,
                       help="identified.json from 'orchestrate identify' (its estimated continuous model; "
                            "default: the scenario's 'plant')")
    model.add_argument("--plant", default=None, metavar="NUM/DEN",
                       help="plant from current [A] to the measurement, SI, coefficients highest power first: "
                            "'1.45e6/1,35,4.69e5'")
    p.add_argument("--out", type=Path, default=None, help="result folder (default: results/<scenario name>-vss)")
    add_backend(p)


def plant(args, system):
    """Numerator, denominator, output unit and a description of the plant given by ``--model``,
    ``--plant`` or the scenario's ``plant``."""
    from ..core.errors import Location, Problem

    if args.plant is None and args.model is None:
        given = system.scenario.plant
        if given is None:
            refuse([Problem(Location(str(system.scenario.path), None, "plant"),
                            "no plant model: give --model identified.json, --plant NUM/DEN, or a "
                            "'plant: {numerator: [...], denominator: [...]}' in the scenario")])
        return list(given.numerator), list(given.denominator), None, f"{given.where}"
    if args.plant is not None:
        try:
            num, den = args.plant.split("/")
            numerator = coefficients(num.split(","))
            denominator = coefficients(den.split(","))
        except ValueError:
            refuse([problem("--plant", args.plant, "expected NUM/DEN, comma-separated coefficients, highest power "
                                                   "first: '1.45e6/1,35,4.69e5'")])
        return numerator, denominator, None, f"--plant {args.plant}"
    return model_file(args.model)


def model_file(path: Path):
    """The continuous model of an ``identified.json`` (:func:`plant`)."""
    from ..core.errors import Location, Problem
    from ..core.reading import read_text
    from ..core.units import Unit

    where = Location(str(path), None, "continuous")
    text = read_text(path, "model file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        refuse([Problem(Location(str(path), e.lineno, ""), f"not JSON: {e.msg}")])
    except RecursionError:
        refuse([Problem(Location(str(path), None, ""), "not JSON: nested too deeply")])
    block = data.get("continuous") if isinstance(data, dict) else None
    try:
        numerator, denominator = coefficients(block["numerator"]), coefficients(block["denominator"])
    except (TypeError, KeyError, ValueError):
        refuse([Problem(where, "no continuous model here: give the identified.json of 'orchestrate identify' whose "
                               "estimate has a continuous form")])
    units = data.get("units")
    unit = units.get("output") if isinstance(units, dict) else None
    known = {"m/s": Unit("m/s", (("m", 1), ("s", -1))), "m": Unit("m", (("m", 1),))}
    return numerator, denominator, known.get(unit), f"{path} ({data.get('output')} per A)"


def coefficients(values) -> list[float]:
    """A transfer function's coefficients: a non-empty list of finite numbers, else ValueError."""
    if not isinstance(values, (list, tuple)) or not values or len(values) > 20:
        raise ValueError(values)
    found = [float(v) for v in values if not isinstance(v, bool)]
    if len(found) != len(values) or not all(math.isfinite(v) for v in found):
        raise ValueError(values)
    return found


def run(args) -> int:
    from ..analyses import control_design as control, vss_report
    from ..core.errors import Location, Problem

    system = load_system(args)
    loop = control.find_loop(system, args.controller)
    inst = system.instances[loop.controller]
    if "c1" not in inst.parameters or "order" not in inst.parameters:
        refuse([Problem(inst.where, f"{loop.controller} ({inst.type.name}) is not a VSS controller (no sliding "
                                    f"plane c1, order)")])
    numerator, denominator, model_unit, source = plant(args, system)
    where = (Location("--plant", None, args.plant) if args.plant else Location(str(args.model), None, "") if args.model
             else system.scenario.plant.where)
    try:
        numerator, denominator, note = control.plant_for(inst.signal_unit, numerator, denominator, model_unit)
        conditions = control.vss_conditions(inst.parameters, numerator, denominator)
    except ValueError as e:
        refuse([Problem(where, str(e))])
    out = out_folder(args, "-vss")
    folder = claim(out, "vss-check")
    vss_report.write(folder.path, system, loop, conditions, numerator, denominator, source, note, args.backend)
    out = commit(folder, out)
    print(f"{args.scenario}: sliding plane of {loop.controller} against {source}" + (f", {note}" if note else ""))
    for c in conditions:
        print(f"  {'holds ' if c.holds else 'FAILS '} {c.equation}: {c.text}: {c.value:.6g} vs {c.bound:.6g}")
    failed = [c for c in conditions if not c.holds]
    print("  the sliding plane exists" if not failed else
          f"  {len(failed)} condition{'s' if len(failed) > 1 else ''} fail: no sliding regime is guaranteed")
    print(f"results: {out}/ (vss_check.json, phase.png, results.csv, run.json, plot.png)")
    return 0
