"""Scenarios end to end through the FMUs: the issue's physical facts, with their tolerances."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import INCH, PSI, SCENARIOS, line_alone, seed_system
from orchestrator.core import runner
from orchestrator.core.results import write_run

BETA, RHO = 1.5e5 * PSI, 0.78e-4 * 4.4482216152605 / INCH**4  # Table II


def simulate(path, overrides=(), backend="fmu"):
    system = runner.load(path, overrides, say=lambda message: None)
    return runner.simulate(system, backend)


def first_peak(t, v):
    """Time and value of the first maximum of ``v``, refined by a parabola through three samples
    (a coarse step would otherwise quantise the peak time to the step)."""
    k = int(np.argmax((v[1:-1] >= v[:-2]) & (v[1:-1] > v[2:]) & (v[1:-1] > 0.5 * v.max()))) + 1
    a, b, c = v[k - 1], v[k], v[k + 1]
    offset = 0.5 * (a - c) / (a - 2 * b + c)
    return t[k] + offset * (t[1] - t[0]), b - 0.25 * (a - c) * offset


@pytest.mark.parametrize("current_ma, linear_speed", [(5, 0.8272), (20, 3.3086)])
def test_open_loop_steady_speed_and_chamber_pressures(write_scenario, current_ma, linear_speed):
    """Table III: steady piston speed within 1 % of the linear value; chambers at (Ps +- PL)/2,
    254.5 / 245.5 psi (the symmetric circuit puts them there whatever the line losses; 0.1 psi)."""
    path = write_scenario(seed_system(signal=f"kind: step\n      amplitude: {current_ma} mA"))
    prepared, result = simulate(path)
    speed = result["cylinder.v"][-1] / INCH
    assert speed == pytest.approx(linear_speed, rel=0.01)
    assert result["cylinder.A.p"][-1] / PSI == pytest.approx(254.5, abs=0.1)
    assert result["cylinder.B.p"][-1] / PSI == pytest.approx(245.5, abs=0.1)
    tail = result["cylinder.v"][-200:]
    assert np.ptp(tail) < 1e-4 * abs(tail.mean())  # settled


def test_step_response_scenario_runs_and_matches_in_process_to_1e_9():
    """The FMI layer adds no error: FMUs and the same models in-process give the same result."""
    _, through_fmus = simulate(SCENARIOS / "step_response.yaml")
    _, in_process = simulate(SCENARIOS / "step_response.yaml", backend="in-process")
    assert through_fmus.columns == in_process.columns
    scale = np.max(np.abs(in_process.data), axis=0)
    assert np.all(np.abs(through_fmus.data - in_process.data) <= 1e-9 * scale)


def test_pressure_step_arrives_after_L_over_c0(write_scenario):
    """Line alone, pressure source at a, blocked end at b: the far end sees nothing before
    L/c0 and then the doubled step, attenuated by the steady friction as exp(-R L / (2 Zc))
    (arrival within one step; amplitude within 0.5 %)."""
    path = write_scenario(line_alone("{type: PressureSource, parameters: {pressure: 1 MPa}}",
                                     "{type: FlowSource, parameters: {flow: 0}}", length="100 in"))
    prepared, result = simulate(path)
    travel = prepared.lines["line"].wave_travel_time
    t, far = result.time, result["end.port.p"]
    arrived = t[np.argmax(far > 1e3)]
    assert abs(arrived - travel) <= prepared.step * (1 + 1e-9)
    assert far[t < travel - 0.5 * prepared.step].max() == 0.0
    area, length = math.pi * (0.25 * INCH) ** 2 / 4, 100 * INCH
    resistance = 128 * 2.8e-6 * PSI / (math.pi * (0.25 * INCH) ** 4)
    impedance = math.sqrt(BETA * RHO) / area
    assert far[np.argmax(far > 1e3)] == pytest.approx(2e6 * math.exp(-resistance * length / (2 * impedance)),
                                                      rel=5e-3)


def test_flow_step_gives_the_joukowsky_amplitude(write_scenario):
    """Flow Q into the 10-inch line: the inlet pressure jumps by Zc Q = rho c0 Q / A (Joukowsky);
    tolerance 0.1 % (the friction of the first half section adds R dx/2 Q, 0.05 % here)."""
    area = math.pi * (0.25 * INCH) ** 2 / 4
    q = 50 * area  # the thesis's line study, Appendix B: inlet flow 50 x the line area
    path = write_scenario(line_alone(f"{{type: FlowSource, parameters: {{flow: {q}}}}}",
                                     "{type: PressureSource, parameters: {pressure: 0}}", length="10 in"))
    prepared, result = simulate(path)
    joukowsky = math.sqrt(BETA * RHO) / area * q
    assert result["source.port.p"][0] == pytest.approx(joukowsky, rel=1e-3)  # from the start time on
    assert result["source.port.p"][1] == pytest.approx(joukowsky, rel=1e-3)


@pytest.fixture(scope="module")
def peak_with_32_sections(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "ref.yaml"
    path.write_text(seed_system(stop_time="0.03 s", length="100 in", sections=32))
    _, result = simulate(path)
    return first_peak(result.time, result["cylinder.v"])


@pytest.mark.parametrize("sections", [8, 16])
def test_100_inch_first_velocity_peak_converges_with_sections(write_scenario, sections, peak_with_32_sections):
    """100-inch lines, 5 mA step: the first velocity peak with 8 and 16 sections agrees with 32
    sections within 3 % in time and 2 % in speed (the thesis's grid-speed artifact is gone).
    Measured for 8 sections: 0.4 % in time, 0.2 % in speed."""
    path = write_scenario(seed_system(stop_time="0.03 s", length="100 in", sections=sections))
    _, result = simulate(path)
    t_peak, v_peak = first_peak(result.time, result["cylinder.v"])
    t_ref, v_ref = peak_with_32_sections
    assert 0.005 < t_ref < 0.02
    assert t_peak == pytest.approx(t_ref, rel=0.03)
    assert v_peak == pytest.approx(v_ref, rel=0.02)


@pytest.mark.parametrize("length", ["0.1 m", "10 m"])
def test_no_nan_and_no_instability_from_minus_20_to_plus_20_mA(write_scenario, length):
    """Currents -20..20 mA, lines 0.1 and 10 m, 1 s: every value finite, pressures bounded,
    +i and -i mirror images (the piston moves the other way at the same speed, 1e-9), and the
    motion settles (at the end stop or at steady speed)."""
    results = {}
    for current in (-20, -5, 5, 20):
        path = write_scenario(seed_system(stop_time="1 s", length=length,
                                          signal=f"kind: step\n      amplitude: {current} mA"), f"i{current}.yaml")
        _, result = simulate(path)
        assert np.all(np.isfinite(result.data))
        for column in ("cylinder.A.p", "cylinder.B.p", "valve.A.p", "valve.B.p"):
            assert np.max(np.abs(result[column])) < 3 * 500 * PSI
        v = result["cylinder.v"]
        tail = v[-len(v) // 10:]
        assert np.ptp(tail) <= 1e-3 * max(abs(v).max(), 1e-9)
        results[current] = result
    for current in (5, 20):
        plus, minus = results[current], results[-current]
        scale = np.max(np.abs(plus["cylinder.v"]))
        np.testing.assert_allclose(minus["cylinder.v"], -plus["cylinder.v"], rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(minus["cylinder.x"], -plus["cylinder.x"], rtol=0,
                                   atol=1e-9 * np.max(np.abs(plus["cylinder.x"])))


def test_two_runs_give_identical_results_csv(tmp_path):
    for name in ("one", "two"):
        prepared, result = simulate(SCENARIOS / "step_response.yaml")
        write_run(tmp_path / name, prepared, result, "fmu")
    assert (tmp_path / "one" / "results.csv").read_bytes() == (tmp_path / "two" / "results.csv").read_bytes()


def test_pulse_test_scenario_records_what_the_issue_names():
    system = runner.load(SCENARIOS / "pulse_test.yaml", say=lambda message: None)
    assert [f"{i}.{v}" for i, v in system.record] == [
        "valve.i", "cylinder.v", "cylinder.x", "valve.A.p", "cylinder.A.p", "cylinder.B.p", "valve.B.p"]
    assert system.stop_time == 1.0
    amplitude = system.instances["signal"].parameters["amplitude"]
    assert amplitude == pytest.approx(0.010)
    assert set(system.instances) == {"signal", "valve", "line_a", "line_b", "cylinder"}


def test_auto_step_takes_the_shortest_line_and_gives_the_others_sections(write_scenario):
    """step: auto: h from the 10-inch line at 4 sections; the 27-inch line gets
    N = round(27/10 * 4) = 11 sections and reports its wave-speed deviation 10.8/11 - 1."""
    text = seed_system(stop_time="0.01 s").replace("  line_b:\n    type: Line\n    parameters: {length: 10 in, sections: 4}",
                                                   "  line_b:\n    type: Line\n    parameters: {length: 27 in, sections: 0}")
    prepared, result = simulate(write_scenario(text))
    assert prepared.step == pytest.approx(10 * INCH / (4 * math.sqrt(BETA / RHO)), rel=1e-12)
    assert prepared.lines["line_a"].sections == 4 and prepared.lines["line_a"].wave_speed_deviation == 0.0
    assert prepared.lines["line_b"].sections == 11 and prepared.lines["line_b"].sections_chosen
    assert prepared.lines["line_b"].wave_speed_deviation == pytest.approx(10.8 / 11 - 1, rel=1e-9)
    assert prepared.parameters["line_b"]["time_step"] == prepared.step


def test_explicit_step_chooses_sections_for_every_line(write_scenario):
    prepared, _ = simulate(write_scenario(seed_system(stop_time="0.01 s", step="20 us", sections=0)))
    assert prepared.step == 20e-6
    assert prepared.lines["line_a"].sections == round(10 * INCH / math.sqrt(BETA / RHO) / 20e-6) == 11


def test_lumped_line_system_with_volume_fmus(write_scenario):
    """Appendix D's lumped-mass line: each line replaced by a Volume holding its oil; the
    steady speed is the same as with the MOC lines (line friction aside, 0.3 %)."""
    volume = math.pi * (0.25 * INCH) ** 2 / 4 * 10 * INCH
    text = seed_system(step="57 us").replace(
        "type: Line\n    parameters: {length: 10 in, sections: 4}", f"type: Volume\n    parameters: {{volume: {volume}}}")
    prepared, result = simulate(write_scenario(text))
    assert prepared.parameters["line_a"]["time_step"] == 57e-6
    assert result["cylinder.v"][-1] / INCH == pytest.approx(0.8272, rel=0.003)


def test_a_pressurised_start_at_rest_stays_at_rest(write_scenario):
    """Every pressure 1 MPa at the start, valve closed: nothing moves and every pressure stays
    1 MPa to round-off (the initial outputs are consistent across every connection)."""
    text = seed_system(stop_time="0.02 s", signal="kind: constant\n      amplitude: 0 mA")
    text = text.replace("  valve: {type: Servovalve}",
                        "  valve: {type: Servovalve, parameters: {initial_pressure_A: 1 MPa, initial_pressure_B: 1 MPa}}")
    text = text.replace("  cylinder: {type: Cylinder}",
                        "  cylinder: {type: Cylinder, parameters: {initial_pressure_A: 1 MPa, initial_pressure_B: 1 MPa}}")
    text = text.replace("{length: 10 in, sections: 4}", "{length: 10 in, sections: 4, initial_pressure: 1 MPa}")
    _, result = simulate(write_scenario(text))
    for column in ("valve.A.p", "valve.B.p", "cylinder.A.p", "cylinder.B.p"):
        np.testing.assert_allclose(result[column], 1e6, rtol=1e-12)
    assert np.all(result["cylinder.v"] == 0.0) and np.all(result["cylinder.x"] == 0.0)
