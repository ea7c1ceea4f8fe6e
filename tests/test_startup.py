"""Start-up (issue 20): what a command imports, how an FMU's Python code is packed and loaded, and
the units converted without pint. Nothing here is timed (the benchmark measures the start-up):
each test checks a cause of a slow start that must not come back."""

from __future__ import annotations

import json
import random
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT, SCENARIOS

import build_fmus
from orchestrator.core import units
from orchestrator.core.units import KNOWN_UNITS, Unit

HEAVY = ("matplotlib", "dask", "distributed", "scipy", "pint")

IMPORTED_BY = """
import io, contextlib, json, sys
from orchestrator.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    try:
        code = main(sys.argv[1:])
    except SystemExit as e:
        code = e.code
print(json.dumps({"code": code, "modules": sorted({m.split(".")[0] for m in sys.modules})}))
"""


def imported_by(*args) -> tuple[int, set[str]]:
    """The exit code of ``orchestrate ARGS`` run in a fresh Python, and the top-level packages it imported."""
    done = subprocess.run([sys.executable, "-c", IMPORTED_BY, *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.splitlines()[-1])
    return found["code"], set(found["modules"])


def test_help_imports_no_numerics_plotting_or_fmi():
    code, modules = imported_by("--help")
    assert code == 0
    assert not modules & {*HEAVY, "numpy", "fmpy", "yaml", "models"}


@pytest.mark.parametrize("scenario", ["pulse_test.yaml", "step_response.yaml", "rig_position_table_vii.yaml", "rig_position.yaml"])
def test_validate_imports_no_plotting_cluster_scipy_or_pint(fmu_dir, scenario):
    """validate sets up the FMUs (FMPy, numpy) and nothing else: every quantity of the shipped
    scenarios is converted without pint, and nothing is plotted or distributed."""
    code, modules = imported_by("validate", SCENARIOS / scenario)
    assert code == 0
    assert {"fmpy", "numpy"} <= modules and not modules & set(HEAVY)


def _packed(fmu: Path) -> tuple[str, dict[str, bytes]]:
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        slave = z.read(f"resources/{build_fmus.SLAVE_FILE}").decode().strip()
        package = slave.split(".")[0]
        return slave, {n: z.read(n) for n in names if n.startswith(f"resources/{package}/")}


def test_an_fmu_holds_its_builds_package_with_the_imports_renamed(fmu_dir):
    slave, files = _packed(fmu_dir / "Line.fmu")
    package = build_fmus.package_name(json.loads((fmu_dir / build_fmus.MANIFEST).read_text())["sources"])
    assert slave == f"{package}.fmus.line_slave"
    for sub in ("models/line/moc.py", "fmus/_component.py", "fmus/cylinder_slave.py", "pythonfmu/fmi2slave.py"):
        assert f"resources/{package}/{sub}" in files
    assert f"resources/{package}/models/line/{build_fmus.BYTECODE}/moc.{sys.implementation.cache_tag}.pyc" in files
    for name, data in files.items():
        if name.endswith(".py"):
            tops = _absolute_imports(data.decode())
            assert not tops & set(build_fmus.PACKAGED), (name, tops)
    assert _packed(fmu_dir / "Cylinder.fmu")[1].keys() == files.keys()  # one package for the build


def _absolute_imports(source: str) -> set[str]:
    import ast

    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            found.add(node.module.split(".")[0])
    return found


def test_renamed_imports_keep_the_lines_and_refuse_what_they_cannot_rename():
    source = ("import models\nimport numpy as np, models.line as line\nfrom models.interface import (Model,\n"
              "    Var)\nfrom .x import y\nfrom pythonfmu import Fmi2Slave  # the base\n\n"
              "def f():\n    from fmus import SLAVES\n    return SLAVES\n")
    renamed = build_fmus.renamed_imports(source, "servo_line_0123456789ab")
    assert renamed.count("\n") == source.count("\n")
    assert renamed.splitlines()[:3] == ["import servo_line_0123456789ab.models as models",
                                        "import numpy as np, servo_line_0123456789ab.models.line as line",
                                        "from servo_line_0123456789ab.models.interface import (Model,"]
    assert "from .x import y" in renamed
    assert "from servo_line_0123456789ab.pythonfmu import Fmi2Slave  # the base" in renamed
    assert "    from servo_line_0123456789ab.fmus import SLAVES" in renamed
    with pytest.raises(ValueError, match=r"<source>:2: write 'import a.b as b'"):
        build_fmus.renamed_imports("\nimport models.line\n", "servo_line_0123456789ab")


LOADS = """
import builtins, json, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
compiled = []
real_compile = builtins.compile
def counting(source, filename, *args, **kwargs):
    compiled.append(str(filename))
    return real_compile(source, filename, *args, **kwargs)
builtins.compile = counting
import ast
real_parse = ast.parse
ast.parse = lambda *a, **k: compiled.append("ast.parse") or real_parse(*a, **k)
def instance(fmu, name):
    folder = extract(fmu, unzipdir=os.path.join(sys.argv[1], name))
    md = read_model_description(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave
line, cylinder, other = (instance(f, n) for f, n in zip(sys.argv[2:5], ("line", "cylinder", "other")))
state = cylinder.serializeFMUstate(cylinder.getFMUstate())
try:
    other.deSerializeFMUstate(state)
    refused = False
except FMICallException:
    refused = True
packages = {m: [p for p in sys.modules[m].__path__] for m in sys.modules if m.startswith("servo_line_")
            and m.endswith(".models")}
print(json.dumps({"compiled": [f for f in compiled if sys.argv[1] in f or f == "ast.parse"], "refused": refused,
                  "packages": packages, "host_models": sys.modules["models"].__file__ if "models" in sys.modules
                  else None}))
"""


def test_fmus_of_a_build_share_its_package_and_another_build_keeps_its_own(fmu_dir, tmp_path):
    """In one process: a Line and a Cylinder of one build import one copy of the build's package,
    from its bytecode (nothing compiled, no syntax tree rewritten); a Cylinder of another build
    (its sources' hash another) imports its own and refuses the first Cylinder's state as
    another build's (its pickle names the first build's classes)."""
    other = tmp_path / "other"  # another build's FMUs, their models not compiled (quicker, and beside the point)
    build = (f"import build_fmus, models._compiled as c; build_fmus.sources_hash = lambda: 'f' * 64; "
             f"c.compile_package = lambda *a, **k: False; "
             f"build_fmus.build_all(build_fmus.Path({str(other)!r}), say=lambda m: None)")
    done = subprocess.run([sys.executable, "-c", build], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    unzipped = tmp_path / "unzipped"
    done = subprocess.run([sys.executable, "-c", LOADS, str(unzipped), str(fmu_dir / "Line.fmu"),
                           str(fmu_dir / "Cylinder.fmu"), str(other / "Cylinder.fmu")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.splitlines()[-1])
    ours = _packed(fmu_dir / "Line.fmu")[0].split(".")[0]
    assert found["compiled"] == []
    assert sorted(found["packages"]) == sorted([f"{ours}.models", "servo_line_ffffffffffff.models"])
    assert [Path(p).parts[-4] for p in found["packages"][f"{ours}.models"]] == ["line", "cylinder"]
    assert found["refused"] and found["host_models"] is None


def test_every_known_unit_is_pints():
    """Each factor is the float pint gives, and a known unit holds no number but its exponents (so
    that a number in it is the number times the factor in pint too)."""
    ureg = units.registry()
    for text, (exponents, factor) in KNOWN_UNITS.items():
        assert not re.search(r"\d", re.sub(r"\^\d+", "", text)), text
        quantity = ureg.Quantity("1 " + text)
        unit = _si(exponents)
        assert {units._DIMENSIONS[d]: int(p) for d, p in quantity.dimensionality.items()} == exponents, text
        assert float(quantity.to(unit.pint_unit()).magnitude) == factor, text


def _si(exponents: dict[str, int], name: str = "si") -> Unit:
    return Unit(name, tuple((b, exponents[b]) for b in units.BASE_UNITS if exponents.get(b)))


NUMBERS = ["0", "-0", "+0", "0.0", "-0.0", "10", "-3", "2.5", "1e-3", "-1E3", "5.", ".5", "3.8467", "1e15", "1e16",
           "5/32", "-5/32", "7/2.5", "1 / 3", "0/3", "3/0", "05", "- 4", "99999999999999999999"]


def test_known_units_convert_to_the_same_floats_as_pint():
    """Every number form, in every known unit, with and without a space, in an SI unit and in a
    unit of another factor: the same float as pint, or the same problem; a number alone too."""
    rng = random.Random(20)
    fast = 0
    for text, (exponents, _) in KNOWN_UNITS.items():
        for unit in (_si(exponents), Unit("scaled", _si(exponents).exponents, 1e-3)):
            for number in NUMBERS + [f"{rng.uniform(-1e3, 1e3):.6g}" for _ in range(10)]:
                for value in (f"{number} {text}", f"{number}{text}"):
                    known = _outcome(units._known_to_si, value, unit)
                    if known is not None:
                        fast += 1
                        assert repr(known) == repr(_outcome(units._pint_to_si, value, unit)), value
    for number in NUMBERS:
        known = _outcome(units._known_to_si, number, Unit("1"))
        assert known is None or repr(known) == repr(_outcome(units._pint_to_si, number, Unit("1"))), number
    assert fast > 20 * len(KNOWN_UNITS)


def _outcome(convert, value: str, unit: Unit):
    try:
        return convert(value, unit)
    except units.UnitProblem as e:
        return f"problem: {e}"


def test_a_unit_outside_the_known_ones_is_still_converted_and_checked():
    metre = Unit("m", (("m", 1),))
    assert units._known_to_si("3 yd", metre) is None
    assert units.to_si("3 yd", metre) == pytest.approx(2.7432, rel=1e-15)
    with pytest.raises(units.UnitProblem, match="has the dimension"):
        units.to_si("3 psi", metre)  # a known unit of another dimension: pint says what is wrong


SIGNALS = [Unit("A", (("A", 1),)), Unit("m", (("m", 1),)), Unit("m/s", (("m", 1), ("s", -1))),
           Unit("Pa", (("kg", 1), ("m", -1), ("s", -2))), Unit("1"), Unit("m3/s", (("m", 3), ("s", -1))),
           Unit("N", (("kg", 1), ("m", 1), ("s", -2)))]
TEMPLATES = ["A/M", "A*s/M", "A/(M*s)", "M", "M/s", "M/s^2", "1/M", "M^2", "A/M/s", "s*M/s", "A/(M/s)"]


@pytest.mark.parametrize("template", TEMPLATES)
def test_unit_templates_are_worked_out_as_pint_does(template):
    for signal in SIGNALS:
        exponents = units._base_template(template, signal)
        assert exponents is not None, (template, signal)
        by_pint, factor = units._pint_template(template, signal)
        assert dict(exponents) == dict(by_pint) and factor == 1.0, (template, signal)
    odd = Unit("mm", (("m", 1),), 1e-3)
    assert units._base_template(template, odd) is None  # another factor: pint's
    assert units.templated("A/M", odd) == Unit("A/mm", (("m", -1), ("A", 1)), 1e3)


def _run(tmp_path, name: str) -> Path:
    from orchestrator import cli

    out = tmp_path / name
    assert cli.main(["run", str(SCENARIOS / "step_response.yaml"), "--set", "stop_time=20 ms", "--out", str(out)]) == 0
    return out


def test_the_plot_worker_draws_what_the_command_draws_itself(fmu_dir, tmp_path, monkeypatch):
    """With a free core a second Python draws plot.png, the same picture, pixel for pixel, as the
    command draws itself when no core is free."""
    from PIL import Image, ImageChops

    from orchestrator.core import figures

    started = []
    original = figures.PlotWorker.__init__

    def counted(self):
        original(self)
        started.append(self._process is not None)
    monkeypatch.setattr(figures.PlotWorker, "__init__", counted)
    monkeypatch.setattr(figures, "core_free", lambda: True)
    drawn = Image.open(_run(tmp_path, "worker") / "plot.png").convert("RGB")
    monkeypatch.setattr(figures, "core_free", lambda: False)
    here = Image.open(_run(tmp_path, "here") / "plot.png").convert("RGB")
    assert started == [True, False]
    assert drawn.size == here.size and ImageChops.difference(drawn, here).getbbox() is None


def test_a_failing_plot_worker_leaves_the_plot_to_the_command(fmu_dir, tmp_path, monkeypatch):
    from orchestrator.core import figures

    monkeypatch.setattr(figures, "core_free", lambda: True)
    monkeypatch.setattr(figures, "_WORKER", "import sys; sys.stdin.read(); sys.exit(3)")
    out = _run(tmp_path, "failed")
    assert (out / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / "results.csv").exists()
