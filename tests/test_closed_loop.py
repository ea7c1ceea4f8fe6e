"""Closed-loop co-simulations with the controller FMUs: the scenarios of the control chapter and
the rig, against what the issue and the thesis say must hold. Tolerances are stated per test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SCENARIOS
from orchestrator.analyses import control_design as control
from orchestrator.core import runner
from orchestrator.core.errors import ScenarioError

INCH = 0.0254


def run(path, overrides=(), fmu_dir=None, record=()):
    system = runner.load(path, list(overrides), fmu_dir, build=False).recording(record)
    loop = control.find_loop(system)
    ev = control.evaluate(system, loop, {}, "fmu", keep=True)
    assert ev.status == "ok", ev.error
    return system, loop, ev


def test_gains_take_the_unit_of_the_measurement(fmu_dir):
    # [A/M] with M = m/s in a velocity loop, M = m in a position loop; the reference source takes M.
    system = runner.load(SCENARIOS / "pid_velocity.yaml", build=False)
    p = system.instances["controller"].parameters
    assert p["Kp"] == pytest.approx(12.98e-3 / INCH, rel=1e-14)
    assert p["Ki"] == pytest.approx(4.4 / INCH, rel=1e-14)
    assert p["Kd"] == pytest.approx(3.96e-6 / INCH, rel=1e-14)
    assert system.instances["reference"].parameters["amplitude"] == pytest.approx(0.8267 * INCH, rel=1e-14)
    assert system.instances["reference"].unit_of("y") == "m/s"
    assert system.instances["controller"].unit_of("Kp") == "A/(m/s)"
    system = runner.load(SCENARIOS / "vss_position.yaml", build=False)
    p = system.instances["controller"].parameters
    assert p["alpha1"] == pytest.approx(10e-3 / INCH, rel=1e-14)
    assert p["alpha2"] == pytest.approx(40e-3 / INCH, rel=1e-14)
    assert system.instances["controller"].unit_of("x3") == "m/s^2"


def test_a_gain_in_the_wrong_unit_is_refused_with_its_place(fmu_dir, write_scenario):
    with pytest.raises(ScenarioError) as e:
        runner.load(SCENARIOS / "pid_velocity.yaml", ["controller.Kp=6.25 mA/in"], build=False)
    text = str(e.value.problems[0])
    assert "--set controller.Kp" in text and "A/(m/s)" in text
    # reference and measurement in different units
    text = (SCENARIOS / "pid_velocity.yaml").read_text()
    text = text.replace("[reference.y, controller.reference]", "[cylinder.x, controller.reference]")
    with pytest.raises(ScenarioError) as e:
        runner.load(write_scenario(text), build=False)
    assert "controller connects to signals in different units (m, m/s)" in str(e.value)


def test_incremental_and_positional_pid_agree_on_one_run(fmu_dir, write_scenario):
    # A positional PID with the same gains, fed the same reference and measurement but driving
    # nothing, beside the incremental one that closes the loop: the same current to 1e-12 of the
    # peak while neither saturates (pid_velocity's gains stay well inside 20 mA).
    text = (SCENARIOS / "pid_velocity.yaml").read_text()
    text = text.replace("  valve:\n", "  shadow:\n    type: PIDController\n    parameters:\n"
                                      "      sample_time: 0.1 ms\n      form: positional\n"
                                      "      Kp: 12.98 mA/(in/s)\n      Ki: 4400 mA/(in/s)/s\n"
                                      "      Kd: 3.96e-3 mA*s/(in/s)\n  valve:\n", 1)
    text = text.replace("  - [controller.current, valve.i]\n", "  - [controller.current, valve.i]\n"
                                                                 "  - [reference.y, shadow.reference]\n"
                                                                 "  - [cylinder.v, shadow.measurement]\n")
    text = text.replace("record: [", "record: [shadow.current, ")
    system = runner.load(write_scenario(text), build=False)
    _, result = runner.simulate(system)
    a, b = result["controller.current"], result["shadow.current"]
    assert np.max(np.abs(a)) < 0.02
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))


def test_pid_velocity_tracks_the_ramp(fmu_dir):
    # the ramp's final speed within 2 % (the issue), measured over the last fifth of 0.3 s
    _, _, ev = run(SCENARIOS / "pid_velocity.yaml")
    final = 0.8267 * INCH
    assert abs(ev.figures["steady_error"]) < 0.02 * final
    assert ev.figures["settling_time"] is not None and ev.figures["steady_ripple"] < 1.0


def test_pid_position_settles_without_oscillation(fmu_dir):
    # 1-inch step: within 2 % by the end and staying there; no sustained oscillation: the
    # position's peak-to-peak over the last 0.2 s under 0.1 % of the step, the current's
    # total variation there under 0.1 A/s.
    _, _, ev = run(SCENARIOS / "pid_position.yaml")
    f = ev.figures
    assert f["settling_time"] is not None and f["settling_time"] < 0.5
    assert f["steady_ripple"] < 0.1 and f["chattering"] < 0.1
    assert abs(f["steady_error"]) < 0.001 * INCH


def test_vss_boundary_layer_cuts_chattering(fmu_dir):
    # vss_position.yaml (the thesis's eq 121-124 with delta0 = 0.5 mA): a 0.1 mm boundary layer
    # against pure switching: chattering index (total variation of the current per second over
    # the last 0.2 s) at least 10 times lower, rise time (10-90 %) at most 20 % longer (the
    # issue). Its price, stated: the piston stops inside the layer, under 0.1 mm short.
    _, _, pure = run(SCENARIOS / "vss_position.yaml")
    _, _, layer = run(SCENARIOS / "vss_position.yaml", ["controller.boundary_layer=0.1 mm"])
    # pure switching settles, then chatters (the current jumps by up to +-5 mA between samples)
    assert pure.figures["settling_time"] is not None and pure.figures["chattering"] > 5.0
    assert layer.figures["chattering"] <= pure.figures["chattering"] / 10
    assert layer.figures["rise_time"] <= 1.2 * pure.figures["rise_time"]
    assert 0 < layer.figures["steady_error"] < 0.1e-3
    # without delta0 (eq 122 as printed) the piston creeps and stops 0.35 mm short
    _, _, creep = run(SCENARIOS / "vss_position.yaml", ["controller.delta0=0 mA"])
    assert creep.figures["settling_time"] > pure.figures["settling_time"] + 0.1
    assert creep.figures["steady_error"] > 0.2e-3


REDESIGNED_RIG_VSS = ["controller.order=2", "controller.c1=5", "controller.c2=0", "controller.alpha1=1.5 A/m",
                      "controller.beta1=0.5 A/m", "controller.alpha2=0", "controller.beta2=0", "controller.delta0=1 mA"]


def _sigma_crossings_per_second(result, after):
    sigma = result["controller.sigma"][result.time > after]
    return np.count_nonzero(np.diff(np.sign(sigma)) != 0) / (result.time[-1] - after)


def test_rig_vss_chatters_and_crosses_the_plane_while_pi_and_pid_settle(fmu_dir, write_scenario):
    # Chapter V with the 26 ms period, over 2 s (the steady state: after 1.6 s). The thesis's VSS
    # (eq 130-133): the current switches between the +-10 mA limits and sigma changes sign at
    # (nearly) every sample, 26 mm short of the reference (stated: a period-2 oscillation of this
    # fast plant). A VSS with delta0 for this period reaches the reference (within 2 %) and
    # chatters there, sigma crossed at nearly every sample. PI and PID settle within 2 % with a
    # current at least 10 times quieter than that VSS's.
    T = 0.026

    def short(name):
        text = (SCENARIOS / name).read_text().replace("stop_time: 3 s", "stop_time: 2 s")
        return write_scenario(text, name)

    _, _, vss = run(short("rig_position_vss_table_vii.yaml"), record=[("controller", "sigma")])
    r = vss.result
    u = r["controller.current"][r.time > 1.6]
    assert np.max(u) == pytest.approx(0.01, rel=1e-9) and np.min(u) == pytest.approx(-0.01, rel=1e-9)
    assert _sigma_crossings_per_second(r, 1.6) > 0.8 / T
    assert 0.02 < vss.figures["steady_error"] < 0.03
    _, _, vss = run(short("rig_position_vss_table_vii.yaml"), REDESIGNED_RIG_VSS, record=[("controller", "sigma")])
    assert vss.figures["settling_time"] is not None and abs(vss.figures["steady_error"]) < 1e-4
    assert vss.figures["chattering"] > 0.05 and _sigma_crossings_per_second(vss.result, 1.6) > 0.8 / T
    for overrides in ([], ["controller.Kp=2.15 A/m", "controller.Ki=160 A/m/s", "controller.Kd=0.00076 A*s/m"]):
        _, _, ev = run(short("rig_position_table_vii.yaml"), overrides)
        f = ev.figures
        assert f["settling_time"] is not None and f["settling_time"] < 1.5, overrides
        assert f["chattering"] < 0.1 * vss.figures["chattering"], overrides
