"""The models compiled (Cython's pure-Python mode, models/_compiled.py) and on the pure path.

The compiled modules must be what runs after an install with a compiler, give the same numbers as
their sources, hand a C caller a kernel that steps the model as ``step`` does, and give way to
their sources as soon as one changes.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import models
from models import Line, LineParameters, SignalSource, SignalSourceParameters, _compiled

ROOT = Path(__file__).resolve().parents[1]
HAVE_COMPILER = shutil.which("cc") is not None or shutil.which("gcc") is not None
compiled = pytest.mark.skipif(not all(v == "compiled" for v in _compiled.status().values()),
                              reason=f"the models run on the pure path here: {_compiled.status()}")

STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double)
REFRESH = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


@pytest.mark.skipif(not HAVE_COMPILER, reason="no C compiler: the install leaves the models pure")
def test_an_install_with_a_compiler_runs_the_compiled_models():
    if os.environ.get(_compiled.PURE_ENVIRONMENT, "") not in ("", "0"):
        pytest.skip("SERVO_LINE_PURE is set")
    assert _compiled.status() == {name: "compiled" for name in _compiled.MODULES}
    assert all(Path(importlib.import_module(f"models.{name}").__file__).suffix == ".so" for name in _compiled.MODULES)


def _double(address: int) -> ctypes.c_double:
    return ctypes.c_double.from_address(address)


@compiled
@pytest.mark.parametrize("sections", [1, 4, 7])
def test_the_kernel_steps_a_line_as_step_does(sections):
    """Two lines driven alike, one by ``step`` and one through the kernel's C entry point and the
    addresses of its variables: the same numbers, bit for bit (tolerance 0)."""
    params = LineParameters(sections=sections, initial_pressure=2e6)
    by_python, by_c = Line(params), Line(params)
    step, refresh, model, variables = by_c.kernel()
    assert set(variables) == {v.attr for v in Line.INPUTS + Line.OUTPUTS}
    c_step, c_refresh = STEP(step), REFRESH(refresh)
    h = by_python.h
    for n in range(60):
        pa, qa = 2e6 + 1e5 * np.sin(n / 5), 1e-6 * np.cos(n / 3)
        pb, qb = 2e6 - 5e4 * n / 60, -2e-6
        for attr, value in zip(("p_a", "q_a", "p_b", "q_b"), (pa, qa, pb, qb)):
            setattr(by_python, attr, value)
            _double(variables[attr]).value = value
        c_refresh(model)
        for out in ("c_a", "c_b", "p_mid", "Zc_a", "Zc_b"):
            assert _double(variables[out]).value == getattr(by_python, out), (n, out)
        by_python.step(n * h, h)
        assert c_step(model, n * h, h) == 0
    assert by_c.p_mid == by_python.p_mid and by_c.c_a == by_python.c_a


@compiled
def test_the_kernel_leaves_what_it_cannot_take_to_python():
    """Another step size, or a non-finite input: code 1 (KERNEL_PYTHON) with the state unchanged,
    and ``step`` gives the located error; an overflow: code 2 (KERNEL_CHECK)."""
    line = Line(LineParameters())
    step, _, model, variables = line.kernel()
    c_step = STEP(step)
    before = (line.c_a, line.c_b, line.p_mid)
    assert c_step(model, 0.0, line.h * 2) == 1
    _double(variables["p_a"]).value = float("nan")
    assert c_step(model, 0.0, line.h) == 1
    assert (line.c_a, line.c_b, line.p_mid) == before
    with pytest.raises(models.StepError, match="non-finite input"):
        line.step(0.0, line.h)
    line.p_a, line.q_a = 1e308, -1e308  # finite inputs whose wave pa - Bm qa overflows
    assert c_step(model, 0.0, line.h) == 2
    with pytest.raises(models.StepError, match="overflowed"):
        line.step(line.h, line.h)


@compiled
def test_a_signal_kernel_evaluates_the_waveform_at_the_end_of_the_step():
    source = SignalSource(SignalSourceParameters(kind="sine", amplitude=2.0, frequency=3.0, phase=0.4))
    step, _, model, variables = source.kernel()
    for t in (0.0, 0.013, 0.5):
        assert STEP(step)(model, t, 0.001) == 0
        assert _double(variables["y"]).value == source.params.value(t + 0.001)


def _pulse_test_csv(tmp_path: Path, name: str, pure: bool) -> bytes:
    env = dict(os.environ)
    env.pop(_compiled.PURE_ENVIRONMENT, None)
    if pure:
        env[_compiled.PURE_ENVIRONMENT] = "1"
    out = tmp_path / name
    subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(ROOT / "scenarios" / "pulse_test.yaml"),
                    "--backend", "in-process", "--out", str(out)], check=True, cwd=ROOT, env=env,
                   capture_output=True)
    return (out / "results.csv").read_bytes()


@compiled
def test_the_pure_path_gives_the_compiled_results_byte_for_byte(tmp_path):
    assert _pulse_test_csv(tmp_path, "pure", True) == _pulse_test_csv(tmp_path, "compiled", False)


# The full metering at its hardest: a second-order spool that overshoots into its stop, with a null
# bias and hysteresis; an underlap and a null leakage (a kink where each edge closes); entrained
# air; cavitation in both port volumes; P connected. Then a first-order spool over an overlap's
# dead band into ports without volume (solved by Newton at every RK4 stage).
_METERED = """
import math
from models import Servovalve, ServovalveParameters
def run(**params):
    v = Servovalve(ServovalveParameters(**params))
    v.c_A = v.c_B = 3e6
    v.Zc_A = v.Zc_B = v.Zc_P = 2.9e10
    v.c_P = 14e6
    v.start(0.0)
    rows = []
    for n in range(1500):
        t = n * 5.7e-5
        v.i = 0.01 if n > 50 and (n // 400) % 2 == 0 else -0.01 if n > 50 else 0.0
        v.c_A, v.c_B = 3e6 + 14e6 * math.sin(565.0 * t), 3e6 - 14e6 * math.sin(565.0 * t)
        v.c_P = 14e6 + 1e5 * math.sin(1885.0 * t)
        v.step(t, 5.7e-5)
        rows.append((v.p_A, v.p_B, v.p_P, v.q_A, v.q_B, v.q_P, v.x_v, v.cavity_volume_A, v.cavity_volume_B))
    return rows
a = run(spool_dynamics="second_order", spool_natural_frequency=150.0, spool_damping=0.15, underlap=2e-6,
        null_leakage=1e-7, air_fraction=0.01, cavitation="dvcm", hysteresis=5e-4, null_bias=2e-4)
b = run(spool_dynamics="first_order", spool_time_constant=2e-3, underlap=-5e-6, port_volume_A=0.0, port_volume_B=0.0)
stroke = ServovalveParameters().spool_gain * ServovalveParameters().rated_current
print(0.999 * stroke < max(abs(r[6]) for r in a) <= stroke, max(r[7] for r in a) > 0, repr(a + b))
"""


@compiled
def test_the_full_metering_compiled_gives_its_sources_results_bit_for_bit():
    """The valve's full metering and its moving spools (models.valve.metering, models.valve.edges,
    models.valve.spool), compiled and from their sources: the same numbers to the bit, with the spool
    at its stop (free, it would overshoot the stroke by half) and a cavity open (the script above)."""
    outputs = []
    for pure in (False, True):
        env = {k: v for k, v in os.environ.items() if k != _compiled.PURE_ENVIRONMENT}
        if pure:
            env[_compiled.PURE_ENVIRONMENT] = "1"
        done = subprocess.run([sys.executable, "-c", _METERED], cwd=ROOT, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        outputs.append(done.stdout)
    assert outputs[0].startswith("True True [(")
    assert outputs[0] == outputs[1]


@compiled
def test_a_changed_source_runs_from_its_source_and_says_so(tmp_path):
    """A copy of the package whose line/moc.py gained a comment: every module from its source (the
    compiled ones share their types), with a warning naming the module."""
    copy = tmp_path / "models"
    shutil.copytree(ROOT / "models", copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "line" / "moc.py").write_text((copy / "line" / "moc.py").read_text() + "\n# edited\n")
    probe = ("import warnings; warnings.simplefilter('always'); import models, models._compiled as c; "
             "print(c.status()['line.moc'], models.line.moc.__file__.endswith('.py'))")
    done = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert done.returncode == 0, done.stderr
    assert "pure (line.moc changed since compiled) True" in done.stdout
    assert "line.moc changed since compiled" in done.stderr and "pip install -e ." in done.stderr


def test_the_compiled_loop_on_two_threads_gives_the_serial_results_bit_for_bit(monkeypatch):
    """The pulse test in-process stepped serially and on two threads (SERVO_LINE_THREADS): the same
    record, bit for bit, and the same warnings (the valve's port A goes below vacuum: a kernel code
    handed back from the parallel step)."""
    from orchestrator.core import runner, stepping

    if not stepping.COMPILED:
        pytest.skip("the master's loop is not compiled here")
    system = runner.load(ROOT / "scenarios" / "pulse_test.yaml", say=lambda message: None)
    runs = {}
    for threads in ("1", "2"):
        monkeypatch.setenv(stepping.THREADS_VARIABLE, threads)
        _, result = runner.simulate(system, "in-process")
        runs[threads] = result
    assert runs["1"].data.tobytes() == runs["2"].data.tobytes()
    assert runs["1"].warnings == runs["2"].warnings and any("below vacuum" in w for w in runs["1"].warnings)
