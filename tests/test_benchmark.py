"""The benchmark's pieces run (``python -m orchestrator.benchmark``): its folder lookup, its tools,
its parsing and one quick default run with its JSON. Nothing here measures or asserts a speed."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from conftest import SHARED, not_shared
from orchestrator import benchmark

STICK = SHARED / benchmark.STICK
needs_compiler = pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                                    reason="no C compiler (gcc or cc) on PATH")


def test_the_shared_folder_is_the_option_else_the_variable_else_beside_the_repository(monkeypatch, tmp_path):
    monkeypatch.delenv(benchmark.SHARED_VARIABLE, raising=False)
    assert benchmark.shared_folder() == benchmark.ROOT.parent / "shared"
    monkeypatch.setenv(benchmark.SHARED_VARIABLE, str(tmp_path / "from-variable"))
    assert benchmark.shared_folder() == tmp_path / "from-variable"
    assert benchmark.shared_folder(tmp_path / "from-option") == tmp_path / "from-option"


def test_us_per_step_is_read_from_the_sticks_line_and_nothing_else():
    assert benchmark.parse_us_per_step("17542 steps in 0.0100 s: 0.570 us/step, RTF 100 (x=1e-4)\n") == 0.57
    assert benchmark.parse_us_per_step("# 20 steps in 1e-4 s: 6.5e-3 us/step (fmi2SetReal ...)") == 6.5e-3
    with pytest.raises(ValueError, match="no 'us/step'"):
        benchmark.parse_us_per_step("17542 steps in 0.0100 s, RTF 100\n")


@needs_compiler
@pytest.mark.skipif(not_shared(STICK) is not None, reason=str(not_shared(STICK)))
def test_the_stick_and_the_c_host_are_compiled_and_the_stick_runs(tmp_path):
    built, why_not = benchmark.build_tools(tmp_path, SHARED)
    assert why_not == {} and set(built) == {"stick", "host"}
    us = benchmark.parse_us_per_step(benchmark._run([str(built["stick"])]))
    assert math.isfinite(us) and us > 0


@needs_compiler
def test_without_the_stick_or_a_compiler_it_says_why(tmp_path, monkeypatch):
    built, why_not = benchmark.build_tools(tmp_path, tmp_path / "no-shared")
    assert set(built) == {"host"} and set(why_not) == {"stick"}
    assert str(tmp_path / "no-shared" / benchmark.STICK) in why_not["stick"] and "--shared" in why_not["stick"]
    monkeypatch.setattr(benchmark.shutil, "which", lambda name: None)
    assert benchmark.build_tools(tmp_path, SHARED) == ({}, {"stick": "no C compiler (gcc or cc) on PATH",
                                                            "host": "no C compiler (gcc or cc) on PATH"})


def test_the_reference_steps_the_line():
    """The C host's reference is a real per-call cost of the Line's step."""
    us = benchmark.compiled_step_reference_us(200)
    assert math.isfinite(us) and us > 0


@needs_compiler
def test_a_default_run_prints_every_figure_beside_its_target_and_writes_them(tmp_path, fmu_dir, capsys):
    """A short pulse test (20 ms), one repeat: every figure of the issue is in the JSON, finite and
    positive, and the table shows each target."""
    text = (benchmark.ROOT / "scenarios" / "pulse_test.yaml").read_text()
    assert "stop_time: 1 s\n" in text
    scenario = tmp_path / "short_pulse.yaml"
    scenario.write_text(text.replace("stop_time: 1 s\n", "stop_time: 20 ms\n"))
    out = tmp_path / "figures.json"
    shared = SHARED if not_shared(STICK) is None else tmp_path / "no-shared"
    assert benchmark.main([str(scenario), "--repeat", "1", "--host-steps", "200", "--shared", str(shared),
                           "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert set(figures) == {"repeat", "stick", "per_step", "startup", "c_host", "targets", "why_not"}
    assert figures["targets"] == benchmark.TARGETS
    (row,) = figures["per_step"]
    assert row["scenario"] == "short_pulse.yaml" and row["steps"] == round(0.02 / (row["step_us"] * 1e-6))
    values = {**row, **figures["startup"], **figures["c_host"], "stick": figures["stick"]["us_per_step"]}
    expected = {"fmu_us_per_step", "in_process_us_per_step", "run_s", "validate_s", "fmu_instantiation_ms",
                "c_host_first_instantiation_s", "us_per_step", "reference_us_per_step", "over_reference"}
    if not_shared(STICK) is None:
        expected |= {"stick", "fmu_over_stick", "in_process_over_stick"}
        assert figures["why_not"] == {}
    else:
        assert set(figures["why_not"]) == {"stick"} and row["fmu_over_stick"] is None
    for key in expected:
        assert isinstance(values[key], float) and math.isfinite(values[key]) and values[key] > 0, key
    assert row["fmu_over_in_process"] == pytest.approx(row["fmu_us_per_step"] / row["in_process_us_per_step"])
    printed = capsys.readouterr().out
    for target in ("<= 5x", "<= 3x", "<= 2 s", "<= 0.5 s", "<= 50 ms", "<= 2x", "x stick", "x ref"):
        assert target in printed
    assert "us" in printed and "ms" in printed and benchmark.REFERENCE in printed
