"""The thesis's rig (Chapter V) calibrated (rig_calibration.yaml) under the thesis's own controllers.

The calibrated rig is about fifteen times slower than Table VII's: at the +-10 mA clamp the
piston moves 9.6 mm/s and takes 15 s for the 5.77 inches. The thesis's PI and PID (Ziegler-
Nichols' gains per LVDT volt at 26 ms) then end in +-10 mA limit cycles about the target, with
either line; the thesis's VSS (eqs 130-137) slides into the target and stays there, the current
back at 0, where the rig chattered. The piston starts within the first sample (26 ms).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from conftest import SCENARIOS
from orchestrator.core import runner

LONG = ["line_a.length=100 in", "line_b.length=100 in"]
PID = ["controller.Kp=0.0030827 A/m", "controller.Ki=8.4447 A/m/s", "controller.Kd=2.6610e-7 A*s/m"]
VSS_100 = ["controller.c1=28", "controller.c2=6", "controller.alpha1=100 mA/(3.8467 in)",
           "controller.beta1=-160 mA/(3.8467 in)", "controller.alpha2=10 mA*s/(3.8467 in)",
           "controller.beta2=-20 mA*s/(3.8467 in)"]
TARGET = 5.77 * 0.0254


def run(name: str, changes: list[str]):
    system = runner.load(SCENARIOS / name, changes, say=lambda m: None)
    _, result = runner.simulate(system, "in-process")
    return result.time, result["cylinder.x"], result["controller.current"]


@pytest.mark.parametrize("lines", [[], LONG], ids=["10 in", "100 in"])
@pytest.mark.parametrize("gains", [[], PID], ids=["PI", "PID"])
def test_the_thesis_pi_and_pid_end_in_limit_cycles_on_the_calibrated_rig(lines, gains):
    t, x, i = run("rig_position.yaml", lines + gains)
    tail = t > 25.0
    assert np.max(i[tail]) == pytest.approx(0.01) and np.min(i[tail]) == pytest.approx(-0.01)  # the clamp, both ways
    assert 0.005 < np.ptp(x[tail]) < 0.02  # 9 to 12 mm peak to peak about the target
    assert abs(np.mean(x[tail]) - (x[0] + TARGET)) < 0.005
    moving = np.gradient(x, t)
    assert t[np.argmax(np.abs(moving) > 0.02 * np.max(np.abs(moving)))] < 0.026  # within the first sample


@pytest.mark.parametrize("changes", [[], LONG + VSS_100], ids=["10 in, eq 130-133", "100 in, eq 134-137"])
def test_the_thesis_vss_slides_into_the_target_on_the_calibrated_rig(changes):
    t, x, i = run("rig_position_vss.yaml", changes)
    tail = t > 20.0
    assert np.max(np.abs(x[tail] - (x[0] + TARGET))) < 1e-4 and np.max(np.abs(i[tail])) < 1e-6
    slew = (t > 2) & (t < 12)
    assert np.mean(np.gradient(x[slew], t[slew])) == pytest.approx(0.0096, rel=0.03)  # 9.6 mm/s at 10 mA


def test_the_rig_scenarios_carry_the_calibration():
    """rig_position.yaml and rig_position_vss.yaml hold rig_calibration.yaml's fit (4 digits;
    tests/test_calibrate.py checks the fit itself)."""
    for name in ("rig_position.yaml", "rig_position_vss.yaml"):
        parameters = yaml.safe_load((SCENARIOS / name).read_text())["components"]
        valve, cylinder = parameters["valve"]["parameters"], parameters["cylinder"]["parameters"]
        assert (valve["orifice_width"], valve["spool_dynamics"], valve["spool_natural_frequency"],
                valve["spool_damping"], cylinder["friction_coefficient"]) == (
            "0.8279 mm", "second_order", "3.825 Hz", 2.027, 0.0001), name
