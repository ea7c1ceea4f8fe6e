"""``orchestrate calibrate``: physical parameters fitted to measured records.

A record the model itself made, with noise, gives back the parameters it was made with, each
within three of its standard errors; a record the model cannot follow is a poor fit that says so;
bad input is a located error that writes nothing. The rig's shipped records are the thesis's
identified responses, eqs 128 and 129.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml
from scipy import signal

from conftest import ROOT, SCENARIOS
from orchestrator.analyses import calibration, calibration_fit
from orchestrator.core import runner
from orchestrator.core.errors import ScenarioError

ORCHESTRATE = [sys.executable, "-m", "orchestrator.cli"]
TRUTH = {"valve.orifice_width": 0.08 * 0.0254, "valve.spool_time_constant": 5e-3}
"""[m], [s]: what the synthetic record is made with."""
DELAY = 4e-3
"""[s] the synthetic record's delay: its step 4 ms after the scenario's."""
NOISE = 0.01
"""The synthetic record's noise, a fraction of its range (one standard deviation)."""


def orchestrate(*args, cwd=ROOT):
    return subprocess.run(ORCHESTRATE + [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("name, numerator, denominator, start", [("10in", 27.0, [1, 90, 625], 0.035),
                                                                 ("100in", 13.28, [1, 68, 400], 0.07)])
def test_the_rig_records_are_the_thesis_eqs_128_and_129(name, numerator, denominator, start):
    record = calibration.read_record(SCENARIOS / "records" / f"rig_velocity_{name}.csv")
    assert record.units == {"time": "s", "velocity": "in/s"} and len(record.time) == 601
    np.testing.assert_allclose(record.time, np.arange(601) * 1e-3, atol=1e-12)
    after = record.time >= start - 1e-9
    _, step = signal.step(signal.lti([numerator], denominator), T=record.time[after] - record.time[after][0])
    np.testing.assert_allclose(record.columns["velocity"][after], 2.5 * step, rtol=1e-8, atol=1e-12)  # 2.5 mA
    assert not record.columns["velocity"][~after].any()


@pytest.mark.parametrize("name, start, zeta, hz", [("10in", 0.035, 1.8, 4.0), ("100in", 0.07, 1.7, 3.2)])
def test_the_second_order_fit_of_a_rig_record_is_table_viii(name, start, zeta, hz):
    from orchestrator.analyses.system_identification import second_order_step

    record = calibration.read_record(SCENARIOS / "records" / f"rig_velocity_{name}.csv")
    model = second_order_step(record.time, record.columns["velocity"], start, 2.5)
    assert model.damping_ratio == pytest.approx(zeta, abs=1e-6)
    assert model.natural_frequency_hz == pytest.approx(hz, abs=0.03)  # Table VIII's two digits: 3.979, 3.183 Hz
    assert model.numerator[0] == pytest.approx(27.0 if name == "10in" else 13.28, rel=1e-6)


def shipped(name: str, out):
    """``orchestrate calibrate scenarios/NAME.yaml`` in-process; its calibration.json and parameters."""
    done = orchestrate("calibrate", SCENARIOS / f"{name}.yaml", "--out", out, "--backend", "in-process")
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "calibration.json").read_text())
    assert [o["case"] for o in data["outputs"]] == ["10 in", "100 in"] and data["status"] == "converged"
    for o in data["outputs"]:  # Table VIII of the measured response (the thesis's own), and a fitted one near it
        measured, model = o["second_order"]["measured"], o["second_order"]["fitted"]
        assert measured["damping_ratio"] == pytest.approx(1.8 if o["case"] == "10 in" else 1.7, abs=1e-3)
        assert 1.0 < model["damping_ratio"] < 2.5 and 2.5 < model["natural_frequency_hz"] < 4.5
    return done.stdout, data, {p["name"]: p for p in data["parameters"]}


def test_the_shipped_rig_calibration_is_poor_and_says_why(tmp_path):
    # one flow gain cannot give both records' steady velocities, 25 % apart (rig_calibration.yaml)
    stdout, data, fitted = shipped("rig_calibration", tmp_path / "rig")
    assert data["verdict"] == "poor" and "POOR FIT" in stdout
    assert [round(100 * o["nrmse"], 1) for o in data["outputs"]] == [12.7, 10.1]
    assert fitted["valve.spool_natural_frequency"]["value"] == pytest.approx(3.83, rel=0.01)
    assert fitted["cylinder.friction_coefficient"]["at_bound"]  # the smooth records have no Coulomb friction
    # the rig scenarios carry this fit, to their 4 digits
    for name in ("rig_position.yaml", "rig_position_vss.yaml"):
        instances = runner.load(SCENARIOS / name, say=lambda m: None).instances
        for target, p in fitted.items():
            instance, _, parameter = target.partition(".")
            assert instances[instance].parameters[parameter] == pytest.approx(p["value"], rel=5e-4), (name, target)


def test_the_rig_calibration_with_the_lines_viscosity_reaches_the_goal(tmp_path):
    out = tmp_path / "rig"
    _, data, fitted = shipped("rig_calibration_line_resistance", out)
    assert data["verdict"] == "good" and all(o["nrmse"] <= 0.05 for o in data["outputs"]), data["outputs"]
    viscosity = fitted["line_a.viscosity"]["value"]
    assert viscosity / (3.47e-6 * 6894.757) == pytest.approx(45, rel=0.05)  # 45 times Table VII's
    scenario = yaml.safe_load((out / "100 in" / "scenario.yaml").read_text())["components"]
    for line in ("line_a", "line_b"):  # one value for both lines (also:), the case's length
        assert scenario[line]["parameters"]["viscosity"] == viscosity
        assert scenario[line]["parameters"]["length"] == "100 in"


def synthetic(folder, delay: float = DELAY, truth: dict = TRUTH, noise: float = NOISE, seed: int = 1) -> None:
    """A record of the step response (first-order spool, 0.1 s) made by the model with ``truth``,
    its step ``delay`` late, noise added, in in/s; and the calibration file that fits it."""
    changes = [f"{k}={v!r}" for k, v in truth.items()] + ["valve.spool_dynamics=first_order", "stop_time=0.1 s",
                                                          f"signal.start_time={delay!r}"]
    _, result = runner.simulate(runner.load(SCENARIOS / "step_response.yaml", changes, say=lambda m: None),
                                "in-process")
    t = np.arange(0.0, 0.1, 5e-4)
    v = np.interp(t, result.time, result["cylinder.v"])
    v = v + np.random.default_rng(seed).normal(0.0, noise * np.ptp(v), t.size)
    np.savetxt(folder / "record.csv", np.column_stack([t, v / 0.0254]), delimiter=",", comments="", fmt="%.12g",
               header="time [s],velocity [in/s]")
    shutil.copy(SCENARIOS / "step_response.yaml", folder / "step_response.yaml")
    (folder / "calibration.yaml").write_text(
        "description: the model's own record, with noise\n"
        "cases:\n"
        "  step:\n"
        "    scenario: step_response.yaml\n"
        "    set: {valve.spool_dynamics: first_order, stop_time: 0.1 s}\n"
        "    record: record.csv\n"
        "    compare:\n"
        "      cylinder.v: {column: velocity}\n"
        "parameters:\n"
        "  valve.orifice_width: {start: 0.03 in, bounds: [0.01 in, 0.5 in], scale: log}\n"
        "  valve.spool_time_constant: {start: 1 ms, bounds: [0.2 ms, 50 ms], scale: log}\n"
        "delay: {start: 0 ms, bounds: [0 ms, 20 ms]}\n")


def test_calibration_recovers_the_parameters_a_record_was_made_with(tmp_path):
    synthetic(tmp_path)
    setup = calibration_fit.resolve(calibration.load(tmp_path / "calibration.yaml"), say=lambda m: None)
    fit = calibration_fit.fit(setup, calibration_fit.local_batch(setup, "in-process"))
    assert fit.status == "converged" and not fit.poor, fit.message
    for name, true in {**TRUTH, "delay": DELAY}.items():
        error = fit.errors[name]
        assert 0 < error < 0.05 * true, (name, fit.values[name], error)
        assert abs(fit.values[name] - true) <= 3 * error, (name, fit.values[name], true, error)
    # the residuals are the noise: the NRMSE is its standard deviation over the range
    assert fit.final.nrmse[("step", "cylinder.v")] == pytest.approx(NOISE, rel=0.2)
    assert fit.correlation.shape == (3, 3) and np.allclose(np.diag(fit.correlation), 1.0)


def test_orchestrate_calibrate_writes_the_fit_and_a_scenario_that_reproduces_it(fmu_dir, tmp_path):
    synthetic(tmp_path, delay=0.0)
    (tmp_path / "calibration.yaml").write_text((tmp_path / "calibration.yaml").read_text().replace(
        "delay: {start: 0 ms, bounds: [0 ms, 20 ms]}\n", ""))
    out = tmp_path / "out"
    done = orchestrate("calibrate", tmp_path / "calibration.yaml", "--out", out, "--workers", "2")
    assert done.returncode == 0, done.stderr
    assert "good fit: every NRMSE at most 5 %" in done.stdout and "valve.orifice_width = " in done.stdout
    data = json.loads((out / "calibration.json").read_text())
    assert data["verdict"] == "good" and data["status"] == "converged" and data["runs"] > data["evaluations"]
    fitted = {p["name"]: p for p in data["parameters"]}
    for name, true in TRUTH.items():
        assert abs(fitted[name]["value"] - true) <= 3 * fitted[name]["standard_error"]
    for png in ("fit.png", "correlation.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "history.csv").read_text().count("\n") == data["evaluations"] + 1
    # the calibrated scenario runs and gives the fitted response
    rerun = orchestrate("run", out / "step" / "scenario.yaml", "--out", tmp_path / "rerun")
    assert rerun.returncode == 0, rerun.stderr
    result = np.genfromtxt(tmp_path / "rerun" / "results.csv", delimiter=",", names=True)
    fit = np.genfromtxt(out / "step" / "fit.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    np.testing.assert_allclose(np.interp(fit["time_s"], result["time"], result["cylinderv"]), fit["fitted"],
                               rtol=1e-9, atol=1e-12)
    assert (tmp_path / "step_response.yaml").read_text() == (SCENARIOS / "step_response.yaml").read_text()


def test_a_record_the_model_cannot_follow_is_a_poor_fit_that_says_so(tmp_path):
    synthetic(tmp_path, delay=0.0)
    t = np.arange(0.0, 0.1, 5e-4)
    v = 0.5 * np.sin(2 * np.pi * 30 * t)  # [in/s] an oscillation the valve's step cannot make
    np.savetxt(tmp_path / "record.csv", np.column_stack([t, v]), delimiter=",", comments="", fmt="%.12g",
               header="time [s],velocity [in/s]")
    out = tmp_path / "out"
    done = orchestrate("calibrate", tmp_path / "calibration.yaml", "--out", out, "--backend", "in-process",
                       "--max-evaluations", "15")
    assert done.returncode == 0, done.stderr
    assert "POOR FIT (the goal: NRMSE at most 5 %): step: cylinder.v NRMSE" in done.stdout, done.stdout
    data = json.loads((out / "calibration.json").read_text())
    assert data["verdict"] == "poor" and data["outputs"][0]["nrmse"] > 0.3  # the sine's RMS over its range: 0.35
    assert "POOR" not in (out / "history.csv").read_text() and (out / "fit.png").is_file()


BAD = {
    "missing column": ("record", "{column: speed}", "compare.cylinder.v.column: no column 'speed' in record.csv; "
                                                    "its columns are 'velocity'"),
    "time not increasing": ("csv", "0.001,0.5\n0.0005,0.6", "record.csv:5 time: time 0.0005 s after 0.001 s: the "
                                                            "time must increase"),
    "unknown parameter": ("yaml", "valve.orifice_wdth: {start: 0.03 in, bounds: [0.01 in, 0.5 in]}",
                          "Servovalve 'valve' has no Real parameter 'orifice_wdth'"),
    "inverted bounds": ("yaml", "valve.orifice_width: {start: 0.03 in, bounds: [0.5 in, 0.01 in]}",
                        "bounds [0.5 in, 0.01 in] are not in increasing order"),
    "start outside": ("yaml", "valve.orifice_width: {start: 0.9 in, bounds: [0.01 in, 0.5 in]}",
                      "start 0.9 in is outside its bounds [0.01 in, 0.5 in]"),
    "units": ("header", "time [s],velocity [psi]", "column 'velocity' in 'psi' against cylinder.v in m/s"),
    "no unit": ("header", "time [s],velocity", "column 'velocity' of record.csv has no unit"),
    "not a number": ("csv", "0.2,fast", "record.csv:4 velocity: 'fast' is not a finite number"),
    "no record": ("file", "", "record.csv: cannot read the record: No such file or directory"),
    "bad scale": ("yaml", "valve.orifice_width: {start: 0.03 in, bounds: [0.01 in, 0.5 in], scale: logarithmic}",
                  "'logarithmic': one of linear, log"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_a_located_error_that_writes_nothing(tmp_path, case):
    synthetic(tmp_path, delay=0.0)
    where, text, message = BAD[case]
    yaml_file, record = tmp_path / "calibration.yaml", tmp_path / "record.csv"
    if where == "record":
        yaml_file.write_text(yaml_file.read_text().replace("{column: velocity}", text))
    elif where == "yaml":
        lines = yaml_file.read_text().splitlines()
        yaml_file.write_text("\n".join(line for line in lines if "valve.orifice_width" not in line) + "\n")
        yaml_file.write_text(yaml_file.read_text().replace("parameters:\n", f"parameters:\n  {text}\n"))
    elif where == "csv":
        rows = record.read_text().splitlines()
        record.write_text("\n".join(rows[:3] + text.splitlines() + rows[5:]) + "\n")
    elif where == "header":
        record.write_text(text + "\n" + record.read_text().split("\n", 1)[1])
    else:
        record.unlink()
    out, before = tmp_path / "out", {p: p.read_bytes() for p in tmp_path.iterdir()}
    done = orchestrate("calibrate", yaml_file, "--out", out, "--backend", "in-process")
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert message in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert not out.exists() and {p: p.read_bytes() for p in tmp_path.iterdir()} == before  # nothing written


def test_a_loaded_calibration_names_every_problem_at_once(tmp_path):
    synthetic(tmp_path, delay=0.0)
    text = (tmp_path / "calibration.yaml").read_text()
    (tmp_path / "calibration.yaml").write_text(text.replace("{column: velocity}", "{column: speed, weight: -1}")
                                               .replace("description:", "descripton:"))
    with pytest.raises(ScenarioError) as e:
        calibration.load(tmp_path / "calibration.yaml")
    messages = [str(p) for p in e.value.problems]
    assert any("descripton: unknown key" in m for m in messages), messages
    assert any("weight: -1: a weight is a number above 0" in m for m in messages), messages
    assert any("no column 'speed'" in m for m in messages), messages


def test_interrupted_it_keeps_the_last_complete_iterate(tmp_path):
    import signal

    synthetic(tmp_path)
    out = tmp_path / "out"
    process = subprocess.Popen(ORCHESTRATE + ["calibrate", str(tmp_path / "calibration.yaml"), "--out", str(out),
                                              "--backend", "in-process"], cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    seen = []
    for line in process.stderr:  # the second evaluation comes after the first Jacobian: an iterate is complete
        seen.append(line)
        if line.startswith("    2  cost"):
            process.send_signal(signal.SIGINT)
            break
    stdout, rest = process.communicate(timeout=120)
    err = "".join(seen) + rest
    assert process.returncode == 130, err
    assert f"the last complete result is in {out}" in err and "Traceback" not in err, err
    data = json.loads((out / "calibration.json").read_text())
    assert data["status"] == "interrupted" and data["evaluations"] >= 1
    assert (out / "fit.png").is_file() and (out / "step" / "scenario.yaml").is_file()
    assert not list(tmp_path.glob(".out.incomplete-*"))
