"""The section-count study (issue 5, item 5; thesis Figures 37-40) through ``orchestrate sweep``:
with the wave speed from the fluid, the servo system's response converges as the sections grow."""

from __future__ import annotations

import csv

import pytest

from conftest import SCENARIOS
from test_cli import orchestrate

C0 = 1113.8636845  # m/s, Table II oil


def test_response_converges_with_the_sections(fmu_dir, tmp_path):
    # 100 and 200-inch lines at 8, 16 and 32 sections, 5 mA step: from 16 to 32 sections the
    # response delay and the first-peak time move by at most one step of the 16-section run (they
    # are read on each run's own time grid: 142 and 285 us), the identified frequency by less
    # than 0.1 %, and the delay never grows with the sections (the thesis's grid-derived wave
    # speed made it grow, Figures 37-40).
    out = tmp_path / "sections"
    done = orchestrate("sweep", SCENARIOS / "step_response.yaml", "--grid", "line_a.length,line_b.length=100 in,200 in",
                       "--grid", "line_a.sections,line_b.sections=8,16,32", "--workers", "2", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 6 and all(r["status"] == "ok" for r in rows)
    by = {(round(float(r["line_a.length [m]"]), 3), int(r["line_a.sections [-]"])): r for r in rows}
    for length in (2.54, 5.08):
        delays = [float(by[(length, n)]["delay_s"]) for n in (8, 16, 32)]
        assert delays[2] <= delays[1] <= delays[0]
        step16 = length / (16 * C0)
        for key in ("delay_s", "first_peak_time_s"):
            assert abs(float(by[(length, 32)][key]) - float(by[(length, 16)][key])) <= 1.01 * step16, (length, key)
        assert float(by[(length, 32)]["identified_frequency_hz"]) == pytest.approx(
            float(by[(length, 16)]["identified_frequency_hz"]), rel=1e-3)
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def _delay(length: str, sections: int, grid_step: str) -> float:
    from orchestrator.core import runner
    from orchestrator.analyses import sweep_point as sweep
    overrides = [f"{line}.{key}={value}" for line in ("line_a", "line_b")
                 for key, value in (("length", length), ("sections", sections), ("thesis_grid_step", grid_step))]
    system = runner.load(SCENARIOS / "step_response.yaml", overrides, build=False)
    prepared, result = runner.simulate(system, "in-process")
    return sweep.summarise(system, result, "valve.i", "cylinder.v")["delay_s"], prepared


def test_the_thesis_grid_wave_speed_reproduces_its_long_delay():
    # thesis_grid_step = 0.1 ms (the thesis's h) on a 10-inch line: a wave crosses one section per
    # step, so the line's delay is N h and the response delay grows with the sections (Figures
    # 39-40: 0.9 ms at 4 sections, 2.0 ms at 16, measured); from the oil it stays 0.68 ms.
    fluid = [_delay("10 in", n, "0 s")[0] for n in (4, 16)]
    assert fluid[1] == pytest.approx(fluid[0], abs=0.0254 / (4 * C0))
    (grid4, prepared4), (grid16, prepared16) = _delay("10 in", 4, "100 us"), _delay("10 in", 16, "100 us")
    assert prepared4.step == prepared16.step == pytest.approx(1e-4, rel=1e-12)
    assert prepared16.lines["line_a"].wave_travel_time == pytest.approx(16e-4, rel=1e-12)
    # The response delay grows by about the lines' extra travel (12 steps), at least 8 steps here.
    assert grid16 - grid4 >= 8e-4
    assert grid4 > fluid[0]


def test_the_thesis_grid_line_has_the_programs_impedance():
    from models.line import Line, LineParameters
    p = LineParameters(length=0.254, sections=4, thesis_grid_step=1e-4)
    assert p.problems() == []
    assert "thesis_grid_step" in str(p.replace(time_step=5.7e-5).problems()[0])
    line = Line(p)
    dx = 0.254 / 4
    assert line.h == 1e-4 and p.wave_travel_time == pytest.approx(4e-4)
    assert p.impedance == pytest.approx(p.density * (dx / (1e-4 / 2)) / p.area, rel=1e-12)  # Co*L, Co := dx/(dt/2)
