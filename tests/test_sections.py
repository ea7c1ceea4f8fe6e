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
    by = {(round(float(r["line_a.length"]), 3), int(r["line_a.sections"])): r for r in rows}
    for length in (2.54, 5.08):
        delays = [float(by[(length, n)]["delay_s"]) for n in (8, 16, 32)]
        assert delays[2] <= delays[1] <= delays[0]
        step16 = length / (16 * C0)
        for key in ("delay_s", "first_peak_time_s"):
            assert abs(float(by[(length, 32)][key]) - float(by[(length, 16)][key])) <= 1.01 * step16, (length, key)
        assert float(by[(length, 32)]["identified_frequency_hz"]) == pytest.approx(
            float(by[(length, 16)]["identified_frequency_hz"]), rel=1e-3)
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"
