"""Sweeps: grid parsing, Dask workers, failed points, and per-point results equal to single runs."""

from __future__ import annotations

import csv

import pytest

from conftest import SCENARIOS, seed_system
from orchestrator import cli
from orchestrator.core import runner
from orchestrator.core.errors import ScenarioError
from orchestrator.core.results import write_run
from orchestrator.analyses.grid_sweep import Sweep, load_sweep_file, parse_grid, run_sweep


def test_grid_axes_vary_their_parameters_together():
    axes = parse_grid(["line_a.length,line_b.length=10 in,100 in", "signal.amplitude=5 mA,0.01"])
    sweep = Sweep(SCENARIOS / "pulse_test.yaml", axes, fixed=("cylinder.mass=50 kg",))
    points = sweep.points()
    assert len(points) == 4
    assert points[0] == ["cylinder.mass=50 kg", "line_a.length=10 in", "line_b.length=10 in", "signal.amplitude=5 mA"]
    assert points[3] == ["cylinder.mass=50 kg", "line_a.length=100 in", "line_b.length=100 in",
                         "signal.amplitude=0.01"]


@pytest.mark.parametrize("text", ["line_a.length", "line_a.length=", "=1,2", "length=1 m"])
def test_malformed_grid_is_a_located_error(text):
    with pytest.raises(ScenarioError, match=r"--grid .*expected INSTANCE\.PARAM"):
        parse_grid([text])


def test_sweep_file_of_the_thesis_tables():
    sweep = load_sweep_file(SCENARIOS / "sweep_lines.yaml")
    assert sweep.scenario == (SCENARIOS / "pulse_test.yaml").resolve()
    assert [a.parameters for a in sweep.axes] == [("line_a.length", "line_b.length"), ("signal.amplitude",)]
    assert len(sweep.points()) == 12


def test_a_wrong_name_stops_the_sweep_before_any_point_runs(tmp_path, fmu_dir):
    sweep = Sweep(SCENARIOS / "step_response.yaml", parse_grid(["line_a.lenght=10 in,20 in"]))
    with pytest.raises(ScenarioError, match="Line has no parameter 'lenght'"):
        run_sweep(sweep, tmp_path / "out", workers=1, say=lambda m: None)
    assert not (tmp_path / "out").exists()


def test_sweep_on_two_workers_records_a_failed_point_and_matches_single_runs(tmp_path, fmu_dir, write_scenario):
    """Three points on two Dask workers: a mass the Cylinder FMU rejects fails only its point
    (recorded with the FMU's reason); the others' results.csv equal a single run's, byte for byte."""
    path = write_scenario(seed_system(stop_time="0.05 s"))
    sweep = Sweep(path, parse_grid(["cylinder.mass=45 kg,-1 kg,90 kg"]))
    records = run_sweep(sweep, tmp_path / "sweep", workers=2, say=lambda m: None)
    assert [r["status"] for r in records] == ["ok", "failed", "ok"]
    assert "rejects mass = -1 kg: must be > 0" in records[1]["error"]
    rows = list(csv.DictReader(open(tmp_path / "sweep" / "sweep.csv")))
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert float(rows[0]["cylinder.mass [kg]"]) == 45.0 and float(rows[1]["cylinder.mass [kg]"]) == -1.0
    assert float(rows[2]["steady_output"]) == pytest.approx(0.021, rel=0.02)
    # twice the mass: the hydraulic natural frequency falls by sqrt(2), the first peak comes later
    assert float(rows[2]["linear_natural_frequency_hz"]) == pytest.approx(
        float(rows[0]["linear_natural_frequency_hz"]) * (45 / 90) ** 0.5, rel=1e-9)
    assert float(rows[2]["first_peak_time_s"]) > float(rows[0]["first_peak_time_s"])
    assert (tmp_path / "sweep" / "sweep.png").is_file()
    for k, mass in ((0, "45 kg"), (2, "90 kg")):
        system = runner.load(path, [f"cylinder.mass={mass}"], say=lambda m: None)
        prepared, result = runner.simulate(system)
        write_run(tmp_path / f"alone{k}", prepared, result, "fmu")
        assert (tmp_path / f"alone{k}" / "results.csv").read_bytes() == \
            (tmp_path / "sweep" / f"point-{k:03d}" / "results.csv").read_bytes()


def test_sweep_cli_needs_a_grid_and_positive_workers(tmp_path, capsys):
    assert cli.main(["sweep", str(SCENARIOS / "step_response.yaml"), "--out", str(tmp_path / "s")]) == 2
    assert "needs at least one --grid axis" in capsys.readouterr().err
    assert cli.main(["sweep", str(SCENARIOS / "step_response.yaml"), "--grid", "cylinder.mass=1 kg",
                     "--workers", "0"]) == 2
    assert "--workers 0: must be at least 1" in capsys.readouterr().err


def test_sweep_on_an_existing_cluster(tmp_path, fmu_dir, write_scenario):
    """--scheduler: the points run on a cluster started elsewhere (here a one-worker local one).
    The sweep file's set: changes every run, its reference: runs once more beside the grid, into
    reference/, as the last row of sweep.csv; the step tests' frequency responses are written and
    overlaid."""
    from dask.distributed import LocalCluster

    write_scenario(seed_system(stop_time="0.02 s"))
    path = write_scenario("scenario: scenario.yaml\nset: {signal.amplitude: 4 mA}\nreference: {cylinder.mass: 60 kg}\n"
                          "grid:\n  - cylinder.mass: [40 kg, 50 kg]\n", "sweep.yaml")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        records = run_sweep(load_sweep_file(path), tmp_path / "s", scheduler=cluster.scheduler_address,
                            say=lambda m: None)
    assert [r["status"] for r in records] == ["ok", "ok", "ok"]
    assert [r["overrides"] for r in records] == [["signal.amplitude=4 mA", "cylinder.mass=40 kg"],
                                                 ["signal.amplitude=4 mA", "cylinder.mass=50 kg"],
                                                 ["signal.amplitude=4 mA", "cylinder.mass=60 kg"]]
    assert (tmp_path / "s" / "point-001" / "results.csv").is_file()
    assert (tmp_path / "s" / "reference" / "results.csv").is_file() and not (tmp_path / "s" / "point-002").exists()
    with open(tmp_path / "s" / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["point"], float(r["cylinder.mass [kg]"])) for r in rows] == [("0", 40), ("1", 50), ("reference", 60)]
    assert float(rows[2]["steady_output"]) == pytest.approx(float(rows[0]["steady_output"]), rel=0.02)
    with open(tmp_path / "s" / "frequency_responses.csv") as f:
        assert {r["point"] for r in csv.DictReader(f)} == {"0", "1", "reference"}
    assert (tmp_path / "s" / "sweep_bode.png").is_file()


def test_a_bad_sweep_file_is_located(tmp_path):
    bad = tmp_path / "s.yaml"
    bad.write_text("scenario: x.yaml\ngrid:\n  - a.b: [1, 2]\ngrid: [\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml:\d+: not valid YAML"):
        load_sweep_file(bad)
    bad.write_text("scenario: x.yaml\ngrid:\n  - a.b: [1, 2]\nscenario: y.yaml\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml:4 scenario: the key 'scenario' appears more than once"):
        load_sweep_file(bad)
