"""Appendix D's lumped-volume lines against the MOC lines (issue 5, item 4), through
``orchestrate compare``: delay, first peak and oscillation frequency at 10, 100 and 200 in."""

from __future__ import annotations

import json

import pytest

from conftest import SCENARIOS
from test_cli import orchestrate


def test_lumped_lines_against_moc_lines(fmu_dir, tmp_path):
    # Lumped volumes oscillate at the lumped-mass theory's natural frequency (Tables IV-V at
    # 5 mA: 110.0, 69.9, 54.2 Hz; within 2 %); the MOC lines lower it (to the laminar network's
    # 38.4 Hz at 200 in, within 3 %) and add the wave travel time L/c0 to the response delay
    # (at least 0.8 L/c0 more than the lumped system's), as the thesis's Figures 28-31 and 34-36.
    out = tmp_path / "lumped"
    done = orchestrate("compare", SCENARIOS / "compare_lumped_lines.yaml", "--out", out)
    assert done.returncode == 0, done.stderr
    cases = {c["case"]: c for c in json.loads((out / "compare.json").read_text())["cases"]}
    c0 = (1.5e5 * 6894.757293168361 / (0.78e-4 * 4.4482216152605 / 0.0254**4)) ** 0.5
    for inches, theory in ((10, 110.0), (100, 69.9), (200, 54.2)):
        lumped, moc = cases[f"lumped {inches} in"], cases[f"MOC {inches} in"]
        assert lumped["oscillation_hz"] == pytest.approx(theory, rel=0.02), inches
        assert moc["oscillation_hz"] <= lumped["oscillation_hz"] * 1.001, inches
        if inches > 10:  # 0.85 and 0.96 L/c0 measured at 100 and 200 in
            assert moc["delay"] - lumped["delay"] >= 0.8 * inches * 0.0254 / c0, inches
        assert moc["first_peak_time"] is not None and lumped["first_peak_time"] is not None
    assert cases["MOC 200 in"]["oscillation_hz"] == pytest.approx(38.4, rel=0.03)
    assert (out / "compare.png").read_bytes()[:4] == b"\x89PNG"
