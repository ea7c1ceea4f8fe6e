"""Benchmarks, each a ratio measured side by side in one run, so that machine speed cancels out.

    python -m orchestrator.benchmark [SCENARIO ...] [--repeat N] [--shared DIR] [--json FILE]
    python -m orchestrator.benchmark --sweep [--workers 2]
    python -m orchestrator.benchmark --tune [--workers 2]
    python -m orchestrator.benchmark --binaries [SCENARIO ...] [--repeat N]
    python -m orchestrator.benchmark --parallel [--repeat N]

The first (default: the pulse test) takes the best of ``N`` runs of each measurement, interleaved
so that a busy moment favours none: (1) the microseconds per step through the FMUs and in-process
beside the measuring stick ``bench/compiled_limit.c`` of the shared folder (the pulse test as one
C program, compiled here with ``gcc -O2`` and run); (2) the start-up: ``orchestrate run`` (with its
plot) and ``validate`` of the first scenario as whole processes, an FMU instantiation through FMPy
(not the first) and the first in a host that is not Python (``tests/c_host/fmi2_host.c``); (3) the
C host's cost per step of one Line FMU beside the compiled step's own. It prints each figure
beside its target (:data:`TARGETS`); ``--json FILE`` writes them. What it cannot measure (no C
compiler, no stick) it says, and measures the rest.

``--sweep``: the same 8-point sweep (the pulse test at 3 to 10 mA) on one and on ``--workers``
workers, and whether every point's ``results.csv`` is the same. ``--tune``: tune's independent
evaluations (``--seed-grid`` on pid_velocity.yaml) here and on ``--workers`` Dask workers, and
whether the ISEs agree. ``--binaries``: each scenario through the project's binary, through
pythonfmu 0.7.0's (the FMUs built again into a temporary folder) and in-process, the ratios to
in-process, the real-time factor, and whether the records are the same. ``--parallel``: a large
system (eight pulse-test circuits side by side) stepped in-process on one thread and on two, and
whether the records are the same bit for bit.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

from .core import runner

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = [ROOT / "scenarios" / "pulse_test.yaml", ROOT / "scenarios" / "step_response.yaml"]
SHARED_VARIABLE = "SERVO_LINE_SHARED"
"""Names the shared folder (``hosts/``, ``bench/``, ``seed/``) when it is not ``../shared``."""
STICK = Path("bench") / "compiled_limit.c"
HOST_SOURCE = ROOT / "tests" / "c_host" / "fmi2_host.c"
TARGETS = {"fmu_over_stick": 5.0, "in_process_over_stick": 3.0, "run_s": 2.0, "validate_s": 0.5,
           "fmu_instantiation_ms": 50.0, "c_host_over_reference": 2.0}
"""Issue 20's aims by key: a step through the FMUs at most 5 times the stick's, in-process 3 times;
run 2 s, validate 0.5 s; an FMU instantiation 50 ms; the C host's step 2 times the compiled step's."""
LINE = {"length": 0.254, "sections": 4, "friction": "steady"}
"""The Line FMU the C host steps (the 10-inch line in 4 sections), its inputs and outputs."""
LINE_INPUTS = {"a.p": 1.0e6, "a.q": 2.0e-5, "b.p": 5.0e5, "b.q": 0.0}
LINE_OUTPUTS = ["a.c", "a.Zc", "b.c", "b.Zc"]
REFERENCE = "the Line's compiled kernel stepped from C, its inputs written and outputs read each step"


def _note(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _run(command: list[str], **options) -> str:
    """The standard output of ``command``; RuntimeError with its stderr's end if it fails."""
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False, **options)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} exited {done.returncode}: {done.stderr.strip()[-800:]}")
    return done.stdout


def shared_folder(given: Path | None = None) -> Path:
    """``given`` (``--shared``), else ``$SERVO_LINE_SHARED``, else ``shared`` beside the repository."""
    if given is None and os.environ.get(SHARED_VARIABLE):
        given = Path(os.environ[SHARED_VARIABLE])
    return Path(given).expanduser().resolve() if given is not None else ROOT.parent / "shared"


def build_tools(folder: Path, shared: Path) -> tuple[dict[str, Path], dict[str, str]]:
    """Compile the stick (``gcc -O2 ... -lm``, else ``cc``) and the C host into ``folder``: the
    executables that could be built (``"stick"``, ``"host"``), and why not the others."""
    import fmpy

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return {}, dict.fromkeys(("stick", "host"), "no C compiler (gcc or cc) on PATH")
    include = Path(fmpy.__file__).parent / "c-code"
    commands = {"stick": (shared / STICK, [cc, "-O2", "-o", str(folder / "stick"), str(shared / STICK), "-lm"]),
                "host": (HOST_SOURCE, [cc, "-std=c99", "-O2", "-I", str(include), "-o", str(folder / "host"),
                                       str(HOST_SOURCE), "-ldl"])}
    built, why_not = {}, {}
    for name, (source, command) in commands.items():
        if not source.is_file():
            why_not[name] = f"no {source}" + (" (see --shared)" if name == "stick" else "")
            continue
        try:
            _run(command)
            built[name] = folder / name
        except RuntimeError as e:
            why_not[name] = str(e)
    return built, why_not


def parse_us_per_step(text: str) -> float:
    """[us] the number before ``us/step`` in ``text`` (the stick's and the C host's report)."""
    found = re.search(r"([0-9][0-9.eE+-]*) us/step", text)
    if found is None:
        raise ValueError(f"no 'us/step' in {text.strip()[:200]!r}")
    return float(found.group(1))


def per_step(paths: list[Path], repeat: int, stick: Path | None) -> tuple[list[dict], float | None]:
    """Best microseconds per step of each scenario through the FMUs and in-process (the master's
    loop), and of the stick [us], interleaved: stick, FMU, in-process, ``repeat`` times."""
    systems = [runner.load(path, say=_note) for path in paths]
    rows = [{"scenario": path.name, "fmu_us_per_step": math.inf, "in_process_us_per_step": math.inf} for path in paths]
    best_stick = math.inf
    for _ in range(repeat):
        if stick is not None:
            best_stick = min(best_stick, parse_us_per_step(_run([str(stick)])))
        for row, system in zip(rows, systems):
            for backend, key in (("fmu", "fmu_us_per_step"), ("in-process", "in_process_us_per_step")):
                prepared, result = runner.simulate(system, backend)
                row.update({key: min(row[key], result.wall_time / result.n_steps * 1e6), "steps": result.n_steps,
                            "step_us": prepared.step * 1e6})
    best_stick = best_stick if stick is not None else None
    for row in rows:
        row["fmu_over_in_process"] = row["fmu_us_per_step"] / row["in_process_us_per_step"]
        for kind in ("fmu", "in_process"):
            row[f"{kind}_over_stick"] = row[f"{kind}_us_per_step"] / best_stick if best_stick else None
    return rows, best_stick


def fmpy_instantiation(folder: Path, md) -> float:
    """[s] ``FMU2Slave``, fmi2Instantiate, fmi2SetupExperiment, fmi2Enter- and ExitInitializationMode
    of the FMU unzipped in ``folder`` through FMPy, at its defaults (freed after the clock stops)."""
    from fmpy.fmi2 import FMU2Slave

    started = time.perf_counter()
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(folder), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="benchmark")
    slave.instantiate(loggingOn=False)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    wall = time.perf_counter() - started
    slave.terminate()
    slave.freeInstance()
    return wall


def startup(path: Path, repeat: int, folder: Path, line: Path) -> dict:
    """Best of ``repeat``, interleaved: ``orchestrate run PATH --out ...`` (with its plot) and
    ``orchestrate validate PATH`` as whole processes [s], and, after a first, one FMPy
    instantiation of the Line FMU unzipped in ``line`` [ms]."""
    from fmpy import read_model_description

    script = Path(sys.executable).with_name("orchestrate")  # the console script, else the module
    command = [str(script)] if script.is_file() else [sys.executable, "-m", "orchestrator.cli"]
    md, scenario = read_model_description(str(line)), str(path.resolve())
    fmpy_instantiation(line, md)
    best = dict.fromkeys(("run_s", "validate_s", "fmu_instantiation_ms"), math.inf)
    for k in range(repeat):
        for key, arguments in (("run_s", ["run", scenario, "--out", str(folder / f"run{k}")]),
                               ("validate_s", ["validate", scenario])):
            started = time.perf_counter()
            _run(command + arguments, cwd=ROOT)  # the whole process, in the repository
            best[key] = min(best[key], time.perf_counter() - started)
        best["fmu_instantiation_ms"] = min(best["fmu_instantiation_ms"], 1e3 * fmpy_instantiation(line, md))
    return best


def compiled_step_reference_us(n: int) -> float:
    """[us] the compiled step's own cost per call, the C host's reference (:data:`REFERENCE`; the
    line and its inputs the C host's), or ``Line.step`` in a Python loop on the pure path."""
    from models import Line, LineParameters

    from .core import stepping

    line = Line(LineParameters(**LINE))
    inputs = {name.split(".")[1] + "_" + name.split(".")[0]: value for name, value in LINE_INPUTS.items()}
    for attr, value in inputs.items():
        setattr(line, attr, value)
    if line.kernel() is not None and stepping.COMPILED:
        return stepping.kernel_loop(line.kernel(), inputs, [v.attr for v in Line.OUTPUTS], n, line.h) / n * 1e6
    started = time.perf_counter()
    for k in range(n):
        line.step(k * line.h, line.h)
    return (time.perf_counter() - started) / n * 1e6


def line_spec(md, folder: Path) -> str:
    """The C host's spec file of the Line unzipped in ``folder``: :data:`LINE` (a choice as its
    number), :data:`LINE_INPUTS`, :data:`LINE_OUTPUTS`."""
    from xml.etree import ElementTree

    from .core.annotations import choices_in, metadata

    choices = choices_in(metadata(ElementTree.parse(folder / "modelDescription.xml").getroot()))
    v = {variable.name: variable for variable in md.modelVariables}
    lines = [f"{v[name].type.lower()} {v[name].valueReference} {choices[name][value] if name in choices else value}"
             for name, value in LINE.items()]
    lines += [f"input {v[name].valueReference} {value!r}" for name, value in LINE_INPUTS.items()]
    return "\n".join(lines + [f"output {v[name].valueReference}" for name in LINE_OUTPUTS]) + "\n"


def host_run(host: Path, line: Path, n: int) -> tuple[float, float]:
    """One ``fmi2_host --time`` run of ``n`` steps of the Line FMU unzipped in ``line``, in no
    environment but ``$SERVO_LINE_PYTHON`` (as a foreign tool's): its first instantiation [s] (the
    FMU starts Python) and its cost per step [us]."""
    from fmpy import read_model_description

    from models import LineParameters

    md, spec = read_model_description(str(line)), line.parent / "line.spec"
    spec.write_text(line_spec(md, line))
    environment = {k: os.environ[k] for k in ("SERVO_LINE_PYTHON",) if k in os.environ}
    out = _run([str(host), "--time", str(line), md.coSimulation.modelIdentifier, md.guid,
                repr(LineParameters(**LINE).communication_step), str(n), str(spec)], env=environment)
    return float(re.search(r"# instantiation ([0-9.eE+-]+) s", out).group(1)), parse_us_per_step(out)


def c_host_stepping(host: Path, line: Path, repeat: int, n: int) -> dict:
    """Best of ``repeat``, interleaved: the C host's first instantiation [s] and cost per step of
    the Line [us], and :func:`compiled_step_reference_us` [us]."""
    best = dict.fromkeys(("first_s", "us_per_step", "reference_us_per_step"), math.inf)
    for _ in range(repeat):
        first, us = host_run(host, line, n)
        best.update(first_s=min(best["first_s"], first), us_per_step=min(best["us_per_step"], us),
                    reference_us_per_step=min(best["reference_us_per_step"], compiled_step_reference_us(n)))
    return best


def measure(paths: list[Path], repeat: int, shared: Path, host_steps: int) -> dict:
    """Every figure of the default run (the keys of :data:`TARGETS` among them); None where a tool
    is missing, and ``why_not`` says why."""
    from .core.ownership import temporary

    host = dict.fromkeys(("first_s", "us_per_step", "reference_us_per_step"))
    with temporary("benchmark") as folder:
        tools, why_not = build_tools(folder, shared)
        _note(f"measuring the steps, best of {repeat} ...")
        rows, stick = per_step(paths, repeat, tools.get("stick"))  # builds the FMUs if they are stale
        with zipfile.ZipFile(runner.default_fmu_dir() / "Line.fmu") as z:
            z.extractall(folder / "Line")
        _note("measuring the start-up ...")
        start = startup(paths[0], repeat, folder, folder / "Line")
        if "host" in tools:
            _note("measuring the C host ...")
            host = c_host_stepping(tools["host"], folder / "Line", repeat, host_steps)
    start["c_host_first_instantiation_s"] = host.pop("first_s")
    host.update(steps=host_steps, reference=REFERENCE, over_reference=host["us_per_step"]
                / host["reference_us_per_step"] if host["us_per_step"] else None)
    return {"repeat": repeat, "stick": {"source": str(shared / STICK), "us_per_step": stick}, "per_step": rows,
            "startup": start, "c_host": host, "targets": TARGETS, "why_not": why_not}


def _row(label: str, value: float | None = None, unit: str = "", ratio: float | None = None, target: str = "") -> str:
    figure = "-" if value is None else f"{value:#.3g} {unit}" if value < 10 else f"{value:.1f} {unit}"
    ratio_text = "" if ratio is None else f"{ratio:.2f}x" if ratio < 10 else f"{ratio:.0f}x"
    return f"  {label:44} {figure:>10} {ratio_text:>7}  {target}".rstrip()


def report(f: dict) -> None:
    """Print the figures of :func:`measure`: three short tables, each figure beside its target."""
    t, s, h = TARGETS, f["startup"], f["c_host"]
    print(f"{'per step, best of ' + str(f['repeat']) + ', interleaved':46} {'':>10} {'x stick':>7}  target")
    print(_row("stick: compiled_limit.c at -O2", f["stick"]["us_per_step"], "us"))
    for r in f["per_step"]:
        print(f"  {r['scenario']}: {r['steps']} steps of {r['step_us']:.2f} us, FMU/in-process "
              f"{r['fmu_over_in_process']:.2f}x")
        print(_row("  FMU", r["fmu_us_per_step"], "us", r["fmu_over_stick"], f"<= {t['fmu_over_stick']:g}x"))
        print(_row("  in-process", r["in_process_us_per_step"], "us", r["in_process_over_stick"],
                   f"<= {t['in_process_over_stick']:g}x"))
    print(f"{'start-up, whole process, best of ' + str(f['repeat']):46} {'':>10} {'':>7}  target")
    print(_row(f"orchestrate run {f['per_step'][0]['scenario']} (+ plot)", s["run_s"], "s", None,
               f"<= {t['run_s']:g} s"))
    print(_row(f"orchestrate validate {f['per_step'][0]['scenario']}", s["validate_s"], "s", None,
               f"<= {t['validate_s']:g} s"))
    print(_row("an FMU instantiation, FMPy (not the first)", s["fmu_instantiation_ms"], "ms", None,
               f"<= {t['fmu_instantiation_ms']:g} ms"))
    print(_row("the first in the C host (starts Python)", s["c_host_first_instantiation_s"], "s"))
    print(f"{'one Line FMU, ' + str(h['steps']) + ' steps of set, doStep, get':46} {'':>10} {'x ref':>7}  target")
    print(_row("C host, per step", h["us_per_step"], "us", h["over_reference"], f"<= {t['c_host_over_reference']:g}x"))
    print(_row("ref: the compiled step's own cost:", h["reference_us_per_step"], "us"))
    print(f"    {h['reference']}")
    for name, why in f["why_not"].items():
        print(f"not measured: the {name}: {why}")


def binaries_ratio(paths: list[Path], repeat: int) -> int:
    import build_fmus

    from .core.output import temporary_folder

    stock = temporary_folder("stock-fmus")
    same = True
    try:
        build_fmus.build_all(stock, say=lambda message: None, native=False)
        print(f"{'scenario':24} {'steps':>6} {'own binary':>16} {'pythonfmu binary':>17} {'in-process':>16} "
              f"{'own/in-proc':>11} {'pythonfmu/in-proc':>17} {'realtime, own':>13}")
        for path in paths:
            systems = {"own": runner.load(path, say=lambda m: None), "pythonfmu": runner.load(path, fmu_dir=stock,
                                                                                            say=lambda m: None)}
            best = {"own": float("inf"), "pythonfmu": float("inf"), "in-process": float("inf")}
            records = {}
            for _ in range(repeat):
                for kind in best:
                    system = systems["own" if kind == "in-process" else kind]
                    _, result = runner.simulate(system, "in-process" if kind == "in-process" else "fmu")
                    best[kind] = min(best[kind], result.wall_time)
                    records[kind] = result.data
            steps = result.n_steps
            same = same and all((records[k] == records["in-process"]).all() for k in records)
            span = steps * (result.time[1] - result.time[0])
            print(f"{path.name:24} {steps:6d} {steps / best['own']:9.0f} step/s {steps / best['pythonfmu']:10.0f} "
                  f"step/s {steps / best['in-process']:9.0f} step/s {best['own'] / best['in-process']:10.2f}x "
                  f"{best['pythonfmu'] / best['in-process']:16.2f}x {span / best['own']:12.3f}x")
        print(f"(best of {repeat} runs each, alternating; records identical: {same})")
    finally:
        shutil.rmtree(stock, ignore_errors=True)
    return 0 if same else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", type=Path,
                        help="scenarios (default: the pulse test; --binaries: the pulse test and the step response)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement (the best counts; default: 3)")
    parser.add_argument("--shared", type=Path, help=f"the shared folder holding {STICK} (default: ${SHARED_VARIABLE}, "
                        "else ../shared beside the repository)")
    parser.add_argument("--host-steps", type=int, default=20000, help="steps of the C host's Line (default: 20000)")
    parser.add_argument("--json", type=Path, help="write the default run's figures to this JSON file")
    parser.add_argument("--sweep", action="store_true", help="measure the sweep's parallel speed-up instead")
    parser.add_argument("--tune", action="store_true", help="measure tune's parallel evaluations instead")
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel runs (default: 2)")
    parser.add_argument("--parallel", action="store_true",
                        help="measure the parallel stepping of a large system (16 lines, 40 instances) instead")
    parser.add_argument("--binaries", action="store_true",
                        help="the project's FMI binary against pythonfmu's and in-process, side by side")
    args = parser.parse_args(argv)
    if args.repeat < 1 or args.host_steps < 1:
        parser.error("--repeat and --host-steps must be at least 1")
    if args.binaries or args.sweep or args.tune or args.parallel:
        from . import benchmark_modes

        if args.parallel:
            return benchmark_modes.parallel_ratio(args.repeat)
        if args.binaries:
            return binaries_ratio(args.scenarios or DEFAULT, args.repeat)
        return benchmark_modes.sweep_ratio(args.workers) if args.sweep else benchmark_modes.tune_ratio(args.workers)
    figures = measure(args.scenarios or DEFAULT[:1], args.repeat, shared_folder(args.shared), args.host_steps)
    report(figures)
    if args.json is not None:
        from .core.strict_json import write_json

        write_json(args.json, figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
