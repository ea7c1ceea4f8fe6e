"""``orchestrate tune``, ``compare`` and ``vss-check``, run for real in a subprocess."""

from __future__ import annotations

import csv
import json

import pytest

from conftest import SCENARIOS
from test_cli import orchestrate

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def short_velocity(write_scenario):
    """pid_velocity.yaml over 60 ms (the ramp and the first settling), so a tuning takes seconds."""
    text = (SCENARIOS / "pid_velocity.yaml").read_text().replace("stop_time: 0.3 s", "stop_time: 0.06 s")
    return write_scenario(text, "pid_velocity_short.yaml")


def test_tune_powell_beats_its_start_and_ziegler_nichols(fmu_dir, short_velocity, tmp_path):
    out = tmp_path / "tune"
    done = orchestrate("tune", short_velocity, "--method", "powell", "--max-evaluations", "40", "--out", out)
    assert done.returncode == 0, done.stderr
    gains = json.loads((out / "gains.json").read_text())
    best = gains["powell"]["best"]["ise"]
    assert best < gains["powell"]["start"]["ise"]
    for name in ("P", "PI", "PID"):
        assert best < gains["ziegler_nichols"][name]["ise"], name
    assert gains["best"]["method"] == "powell"
    assert gains["units"]["Kp"] == "A/(m/s)" and gains["units"]["ise"] == "(m/s)^2*s"
    # the start is the scenario's gains (the thesis's, in SI)
    assert gains["powell"]["start"]["gains"]["Kp"] == pytest.approx(12.98e-3 / 0.0254, rel=1e-12)
    rows = list(csv.DictReader(open(out / "history.csv")))
    assert len(rows) == gains["powell"]["evaluations"] and 5 <= len(rows) <= 45
    assert min(float(r["ise"]) for r in rows if r["ise"]) == pytest.approx(best, rel=1e-9)  # the history shows it
    assert float(rows[0]["ise"]) == pytest.approx(gains["powell"]["start"]["ise"], rel=1e-9)
    for png in ("reaction.png", "tune.png"):
        assert (out / png).read_bytes()[:8] == PNG
    assert "Powell best" in done.stdout and "Ziegler-Nichols PID" in done.stdout
    rc = gains["reaction_curve"]
    assert rc["step_current"] == 0.005 and rc["R_s"] > 0 and 0 < rc["L_d"] < 0.01


def test_tune_ziegler_nichols_and_params(fmu_dir, short_velocity, tmp_path):
    out = tmp_path / "zn"
    done = orchestrate("tune", short_velocity, "--method", "ziegler-nichols", "--step-current", "2 mA", "--out", out)
    assert done.returncode == 0, done.stderr
    gains = json.loads((out / "gains.json").read_text())
    rc = gains["reaction_curve"]
    R, L = rc["R_s"], rc["L_d"]
    assert gains["ziegler_nichols"]["PID"]["gains"] == {"Kp": 1.2 / (R * L), "Ki": 0.6 / (R * L**2), "Kd": 0.6 / R}
    assert gains["powell"] is None and (out / "history.csv").read_text().strip() == "n,phase,Kp,Ki,Kd,ise,status"
    # Powell over Kp and Ki only: Kd keeps its start in every evaluation
    out = tmp_path / "pi"
    done = orchestrate("tune", short_velocity, "--method", "powell", "--params", "Kp,Ki", "--max-evaluations", "8",
                       "--start", "0.5 A/(m/s),170 A/(m/s)/s,0 A*s/(m/s)", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(out / "history.csv")))
    assert rows and all(float(r["Kd"]) == 0.0 for r in rows)
    assert float(rows[0]["Kp"]) == 0.5 and float(rows[0]["Ki"]) == 170.0


def test_tune_on_dask_workers_with_a_seed_grid(fmu_dir, short_velocity, tmp_path):
    # The Ziegler-Nichols runs and the seed grid (3 values of Kp) on 2 Dask workers; Powell then
    # starts from the best seed, and its start is no worse than the scenario's gains.
    out = tmp_path / "seeded"
    done = orchestrate("tune", short_velocity, "--method", "powell", "--params", "Kp", "--seed-grid",
                       "--workers", "2", "--max-evaluations", "6", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "on 2 Dask workers" in done.stderr
    rows = list(csv.DictReader(open(out / "history.csv")))
    seeds = [r for r in rows if r["phase"] == "seed"]
    assert [float(r["Kp"]) for r in seeds] == pytest.approx([f * 12.98e-3 / 0.0254 for f in (1 / 3, 1, 3)], rel=1e-9)
    best_seed = min(seeds, key=lambda r: float(r["ise"]))
    first = next(r for r in rows if r["phase"] == "powell")
    assert first["Kp"] == best_seed["Kp"] and first["ise"] == best_seed["ise"]  # the same run, on either side
    gains = json.loads((out / "gains.json").read_text())
    assert gains["powell"]["seeds"] == 3 and gains["powell"]["best"]["ise"] <= float(best_seed["ise"]) * (1 + 1e-9)


@pytest.mark.parametrize("args,expected", [
    (("--method", "powell", "--params", "Kp,Kx"), "--params Kp,Kx: Kx: the gains to vary are some of Kp, Ki, Kd"),
    (("--method", "powell", "--start", "1,2"), "--start 1,2: expected three gains KP,KI,KD"),
    (("--method", "powell", "--start", "1 mA/in,2,3"), "--start 1 mA/in: Kp:"),
    (("--method", "powell", "--step-current", "5 mm"), "--step-current 5 mm:"),
    (("--method", "powell", "--step-current", "0 mA"), "--step-current 0 mA: must be from 1 uA to 1 A in magnitude"),
    (("--method", "powell", "--step-current", "1e-6 uA"), "--step-current 1e-6 uA: must be from 1 uA to 1 A"),
    (("--method", "powell", "--ftol", "inf"), "--ftol inf: must be a relative tolerance above 0, at most 1"),
    (("--method", "powell", "--controller", "valve"), "'valve' is not a controller in the scenario"),
])
def test_tune_refuses_bad_options(fmu_dir, args, expected, tmp_path):
    done = orchestrate("tune", SCENARIOS / "pid_velocity.yaml", *args, "--out", tmp_path / "x")
    assert done.returncode == 2, done.stderr
    assert expected in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "x").exists()


def test_tune_needs_a_pid(fmu_dir, tmp_path):
    done = orchestrate("tune", SCENARIOS / "step_response.yaml", "--method", "powell", "--out", tmp_path / "x")
    assert done.returncode == 2 and "the scenario has no controller" in done.stderr
    done = orchestrate("tune", SCENARIOS / "vss_velocity.yaml", "--method", "powell", "--out", tmp_path / "x")
    assert done.returncode == 2 and "tune tunes a PID" in done.stderr


def test_compare_plots_and_tabulates_the_cases(fmu_dir, tmp_path):
    out = tmp_path / "cmp"
    done = orchestrate("compare", SCENARIOS / "compare_velocity.yaml", "--out", out)
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "compare.json").read_text())
    cases = {c["case"]: c for c in data["cases"]}
    assert list(cases) == ["open loop", "PID", "VSS"]
    assert data["unit"] == "m/s"
    # the open loop's 5 mA steady speed is the reference (Table III): its steady error is the
    # lines' friction, -0.06 % (test_system); PID's is nil; the VSS chatters
    assert abs(cases["open loop"]["steady_error"]) < 0.002 * 0.8267 * 0.0254
    assert cases["PID"]["settling_time"] is not None and cases["VSS"]["settling_time"] is None
    assert cases["VSS"]["chattering"] > 100 * cases["PID"]["chattering"]
    assert (out / "compare.png").read_bytes()[:8] == PNG
    rows = list(csv.reader(open(out / "compare.csv")))
    assert rows[0][0] == "case" and rows[0][1] == "delay [s]" and len(rows) == 4
    for folder in ("open-loop", "PID", "VSS"):
        assert (out / folder / "results.csv").is_file()
    assert "settling [ms]" in done.stdout and "open loop" in done.stdout


def test_compare_file_errors_say_where(fmu_dir, write_scenario, tmp_path):
    path = write_scenario("""
        description: x
        variable: cylinder.v
        case:
          PID: {scenario: pid_velocity.yaml}
        """, "bad_compare.yaml")
    done = orchestrate("compare", path, "--out", tmp_path / "x")
    assert done.returncode == 2
    assert "bad_compare.yaml:3 case: unknown key (did you mean 'cases'?)" in done.stderr
    assert "bad_compare.yaml cases: missing" in done.stderr
    path = write_scenario(f"""
        cases:
          PID: {{scenario: {SCENARIOS / 'pid_velocity.yaml'}, set: {{controller.Kq: 1}}}}
          open: {{scenario: nowhere.yaml}}
        """, "bad_cases.yaml")
    done = orchestrate("compare", path, "--out", tmp_path / "x")
    assert done.returncode == 2
    assert "bad_cases.yaml:3 cases.open.scenario: no scenario file 'nowhere.yaml'" in done.stderr
    path = write_scenario(f"""
        cases:
          PID: {{scenario: {SCENARIOS / 'pid_velocity.yaml'}, set: {{controller.Kq: 1}}}}
        """, "bad_set.yaml")
    done = orchestrate("compare", path, "--out", tmp_path / "x")
    assert done.returncode == 2 and "(case 'PID') PIDController has no parameter 'Kq'" in done.stderr
    path = write_scenario(f"""
        cases:
          open loop: {{scenario: {SCENARIOS / 'step_response.yaml'}}}
        """, "no_reference.yaml")
    done = orchestrate("compare", path, "--out", tmp_path / "x")
    assert done.returncode == 2 and "its reference must be given" in done.stderr
    assert not (tmp_path / "x").exists()


IDENTIFIED = "1.45e6/1,35,4.69e5"  # the 10-inch pulse test's estimate (m/s per A), identify's output


def test_vss_check_against_a_model(fmu_dir, tmp_path):
    # The thesis's position plane (eq 121-124) against the identified velocity model, integrated
    # once: eq 89 holds for both switched states with this plant (gamma1 = -c1 (c2 - a3) etc.).
    model = tmp_path / "identified.json"
    model.write_text(json.dumps({"output": "cylinder.v", "units": {"input": "A", "output": "m/s"},
                                 "continuous": {"numerator": [1.45e6], "denominator": [1.0, 35.0, 4.69e5]}}))
    out = tmp_path / "vss"
    done = orchestrate("vss-check", SCENARIOS / "vss_position.yaml", "--model", model, "--out", out)
    assert done.returncode == 0, done.stderr
    assert "integrated once" in done.stdout and "the sliding plane exists" in done.stdout
    data = json.loads((out / "vss_check.json").read_text())
    assert data["exists"] and len(data["conditions"]) == 4
    assert data["plant"]["denominator"] == [1.0, 35.0, 4.69e5, 0.0]
    assert (out / "phase.png").read_bytes()[:8] == PNG
    # the thesis's velocity law switches a gain on x2 = x_n, outside eq 88: said so
    done = orchestrate("vss-check", SCENARIOS / "vss_velocity.yaml", "--plant", IDENTIFIED, "--out", tmp_path / "v")
    assert done.returncode == 0, done.stderr
    assert "FAILS  eq 88" in done.stdout and "no sliding regime is guaranteed" in done.stdout


@pytest.mark.parametrize("args,expected", [
    (("--plant", "1,2"), "--plant 1,2: expected NUM/DEN"),
    (("--plant", "1/1,2,3,4"), "the plant's denominator has degree 3, but the sliding plane has order 2"),
    (("--model", "nowhere.json"), "nowhere.json: cannot read"),
])
def test_vss_check_refuses_bad_models(fmu_dir, args, expected, tmp_path):
    done = orchestrate("vss-check", SCENARIOS / "vss_velocity.yaml", *args, "--out", tmp_path / "x")
    assert done.returncode == 2, done.stderr
    assert expected in done.stderr and "Traceback" not in done.stderr
    done = orchestrate("vss-check", SCENARIOS / "pid_velocity.yaml", "--plant", "1/1,2,3", "--out", tmp_path / "x")
    assert done.returncode == 2 and "is not a VSS controller" in done.stderr


def test_vss_check_uses_the_scenario_plant_and_checks_it(fmu_dir, write_scenario, tmp_path):
    done = orchestrate("vss-check", SCENARIOS / "vss_position.yaml", "--out", tmp_path / "v")
    assert done.returncode == 0, done.stderr
    assert "vss_position.yaml:" in done.stdout and "plant" in done.stdout and "the sliding plane exists" in done.stdout
    text = (SCENARIOS / "vss_position.yaml").read_text()
    bad = text.replace("plant: {numerator: [1.4516e6], denominator: [1, 35.02, 4.6867e5, 0]}",
                       "plant: {numerator: [1.4516e6], denominator: [1, x, 4.6867e5, 0]}")
    done = orchestrate("vss-check", write_scenario(bad), "--out", tmp_path / "x")
    assert done.returncode == 2 and "plant: a model of the loop's plant" in done.stderr
    none = text[:text.index("# The plant for orchestrate vss-check")]
    done = orchestrate("vss-check", write_scenario(none, "noplant.yaml"), "--out", tmp_path / "x")
    assert done.returncode == 2 and "no plant model: give --model identified.json" in done.stderr


def test_tune_says_when_the_loop_has_the_wrong_sign(fmu_dir, short_velocity, write_scenario, tmp_path):
    # valve ports swapped: a positive current drives the piston backwards, no reaction curve
    text = short_velocity.read_text().replace("[valve.A, line_a.a]", "[valve.B, line_a.a]")
    text = text.replace("[line_b.b, valve.B]", "[line_b.b, valve.A]")
    done = orchestrate("tune", write_scenario(text, "swapped.yaml"), "--method", "ziegler-nichols",
                       "--out", tmp_path / "x")
    assert done.returncode == 1, done.stderr
    assert "does not move in the direction of the step" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "x").exists()
