"""``orchestrate line-study`` (issue 5, item 3): the thesis's FDM, the MOC Line FMU with steady
and unsteady friction, and the exact laminar line, on the thesis's line study."""

from __future__ import annotations

import json

import pytest

from test_cli import orchestrate

PNG = b"\x89PNG\r\n\x1a\n"


def test_line_study_table(fmu_dir, tmp_path):
    # 200-inch, 1/8-inch line, 50 in/s into the inlet, outlet open (Appendices B-C). The thesis's
    # finding holds: its FDM (4 sections, 0.5 ms) oscillates lower and is more damped than the
    # MOC with the same (steady) friction (by 1.5 % and 3 % here). Against the exact line, both
    # are some 12-14 % high in frequency and 30 % short of its damping; the MOC with unsteady
    # friction is within 1 % in frequency and 2 % in damping, its inlet pressure within 3 % RMS.
    out = tmp_path / "study"
    done = orchestrate("line-study", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = {r["method"]: r for r in json.loads((out / "line_study.json").read_text())["methods"]}
    fdm, swapped = rows["FDM (Appendix B)"], rows["FDM, order swapped"]
    steady, unsteady = rows["MOC, steady friction (FMU)"], rows["MOC, unsteady friction (FMU)"]
    exact = rows["exact laminar line"]
    assert fdm["frequency_hz"] < steady["frequency_hz"] and fdm["damping_ratio"] > steady["damping_ratio"]
    assert swapped["frequency_hz"] == pytest.approx(fdm["frequency_hz"], rel=1e-3)  # the order hardly matters
    assert steady["frequency_error_percent"] > 10 and steady["damping_ratio"] < 0.8 * exact["damping_ratio"]
    assert abs(unsteady["frequency_error_percent"]) < 1.0
    assert unsteady["damping_ratio"] == pytest.approx(exact["damping_ratio"], rel=0.02)
    assert unsteady["rms_error_percent"] < 3.0 < fdm["rms_error_percent"]
    assert (out / "line_study.png").read_bytes()[:8] == PNG
    assert "exact laminar line" in done.stdout and (out / "line_study.csv").read_text().startswith("method,")


def test_line_study_refuses_bad_options(fmu_dir, tmp_path):
    done = orchestrate("line-study", "--length", "5 mm/s", "--fdm-sections", "1", "--out", tmp_path / "x")
    assert done.returncode == 2
    assert "--length 5 mm/s:" in done.stderr and "--fdm-sections 1: must be at least 2" in done.stderr
    assert not (tmp_path / "x").exists()
