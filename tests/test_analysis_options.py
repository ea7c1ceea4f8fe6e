"""``identify`` and ``line-study``: every bad option is refused by name, with its value and what is
valid, in bounded time and memory, before anything runs; what they write is strict JSON; their
figures keep every label inside its axes, and the exact line starts without an artefact."""

from __future__ import annotations

import argparse
import json
import math
import re
import time
import tracemalloc
import warnings

import numpy as np
import pytest
from scipy import signal

from conftest import SCENARIOS
from models import SignalSourceParameters
from orchestrator import cli
from orchestrator.analyses import identify_report, line_study_report
from orchestrator.analyses import system_identification as ident
from orchestrator.analyses.linear_models import linear_block
from orchestrator.commands import identify as identify_command
from orchestrator.commands import line_study as line_study_command
from orchestrator.core import runner
from orchestrator.core.errors import Location, Problem, ScenarioError

PULSE = str(SCENARIOS / "pulse_test.yaml")
SECONDS = 2.0
PEAK_BYTES = 500e6
PS2 = "1.72369e6 Pa"  # half the pulse test's supply pressure (500 psi)
AT_PS2 = [f"{name}={PS2}" for name in ("valve.initial_pressure_A", "valve.initial_pressure_B", "line_a.initial_pressure",
                                       "line_b.initial_pressure", "cylinder.initial_pressure_A",
                                       "cylinder.initial_pressure_B")]


@pytest.fixture(scope="module", autouse=True)
def warm(fmu_dir):
    """Imports, pint and the FMU catalog once: not any case's cost."""
    assert cli.main(["validate", PULSE]) == 0


def refused(capsys, tmp_path, *argv, patterns=(), memory=False):
    """Run ``orchestrate argv`` in-process; it must exit 2 within :data:`SECONDS` with every pattern in
    its message, no traceback, nothing written (and, with ``memory``, under :data:`PEAK_BYTES`)."""
    out = tmp_path / "out"
    capsys.readouterr()
    if memory:
        tracemalloc.start()
    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = cli.main([*map(str, argv), "--out", str(out)])
    elapsed = time.perf_counter() - started
    peak = tracemalloc.get_traced_memory()[1] if memory else 0
    if memory:
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and "RuntimeWarning" not in err, err
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]
    for pattern in patterns:
        assert re.search(pattern, err), (pattern, err)
    assert elapsed < SECONDS, (elapsed, err)
    assert peak < PEAK_BYTES, peak
    assert not out.exists()
    return err


# --- 1. --fmax within what the record can say --------------------------------------------------

@pytest.mark.parametrize("fmax", ["1e15 Hz", "1e-300 Hz", "9 kHz"])
def test_fmax_beyond_the_record_is_refused(fmax, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--fmax", fmax,
            patterns=[r"--fmax \S+ Hz: must be from 1 Hz \(1 over the record's length of 1 s\) to 8770\.\d+ Hz "
                      r"\(the Nyquist frequency of the record, sampled every 5\.70088e-05 s\)"])


# --- 2. the estimation's and the pulse test's work, estimated before anything runs --------------

def test_a_nanosecond_estimation_step_is_refused_before_anything_is_allocated(capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--estimation-step", "1ns", memory=True,
            patterns=[r"--estimation-step 1e-09 s: 1 s from 0 s at 1e-09 s is 1e\+09 samples, more than the "
                      r"100 000 the estimation takes \(roughly 6\.94 h at 40000 samples/s\); use a step of at least "
                      r"1\.01e-05 s"])


def test_an_estimation_step_finer_than_the_record_is_refused(capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--estimation-step", "20 us",
            patterns=[r"--estimation-step 2e-05 s: less than half the record's sampling interval of 5\.70088e-05 s: "
                      r"most of its samples would be the record's interpolated; use at least 2\.86e-05 s"])


def test_a_record_too_long_for_the_fourier_integrals_is_refused_at_its_stop_time(capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--set", "stop_time=100 s", "--estimation-step", "10 ms",
            memory=True, patterns=[r"--set stop_time=100 s: stop_time = 100 s records 1754118 samples .* more than "
                                   r"2e\+08 .*output_interval"])


@pytest.mark.parametrize("argv, pattern", [
    (["--stop-time", "1e9s"], r"--stop-time 1e9s: the MOC's 16 sections take a step of L/\(N c0\) = 0\.000285 s: the "
                              r"stop time 1e\+09 s is 3\.508e\+12 steps, more than the 500 000"),
    (["--stop-time", "1e9s"], r"--stop-time 1e9s: the stop time 1e\+09 s at the FDM's step of 0\.0005 s is 2e\+12 steps"),
    (["--fdm-step", "1e-12s"], r"--fdm-step 1e-12s: the stop time 0\.15 s at the FDM's step of 1e-12 s is 1\.5e\+11 "
                               r"steps, more than the 500 000 the line study takes; .*a step of at least 3e-07 s"),
    (["--sections", "10000", "--stop-time", "1 s"], r"--stop-time 1 s: the MOC's 10000 sections take a step"),
    (["--fdm-sections", "5000", "--fdm-step", "1 us"], r"--fdm-sections 5000: the FDM's 5001 nodes over 1\.5e\+05 "
                                                        r"steps are 7\.50\d*e\+08 node values"),
])
def test_line_study_work_is_refused_by_option_before_anything_runs(argv, pattern, capsys, tmp_path):
    refused(capsys, tmp_path, "line-study", *argv, memory=True, patterns=[pattern])


# --- 3, 4. finite numbers only, in and out -------------------------------------------------------

@pytest.mark.parametrize("initial", ["nan,nan,nan", "inf,0,0", "1,2", "-2,0.93,1e400"])
def test_non_finite_initial_estimates_are_refused(initial, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, f"--initial={initial}",
            patterns=[rf"--initial {re.escape(initial)}: expected three finite numbers A1,A2,B"])


def test_an_initial_estimate_far_from_any_sampled_system_is_refused(capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--initial=1e3,0,0", patterns=[r"\|a1\| and \|a2\| must be at most 10"])


def strict(text: str):
    """JSON with only finite numbers: NaN and infinities are not JSON."""
    def refuse(name):
        raise ValueError(f"{name} in the JSON")
    return json.loads(text, parse_constant=refuse)


def test_identify_and_line_study_write_strict_json(tmp_path, capsys):
    out = tmp_path / "id"
    assert cli.main(["identify", str(SCENARIOS / "step_response.yaml"), "--set", "stop_time=0.05 s", "--backend",
                     "in-process", "--out", str(out)]) == 0
    found = strict((out / "identified.json").read_text())
    assert found["natural_frequency_hz"] > 0
    out = tmp_path / "ls"
    assert cli.main(["line-study", "--stop-time", "5 ms", "--backend", "in-process", "--out", str(out)]) == 0
    rows = strict((out / "line_study.json").read_text())["methods"]
    assert all(row["damping_ratio"] is None for row in rows)  # too short to measure: null, not NaN
    assert identify_report.finite({"a": math.nan, "b": (math.inf, np.float64(1.5)), "c": np.int64(3)}) == \
        {"a": None, "b": [None, 1.5], "c": 3}


# --- 5. the trusted band ---------------------------------------------------------------------------

@pytest.mark.parametrize("band", ["inf", "nan", "1", "100", "-20"])
def test_band_db_outside_its_range_is_refused(band, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, f"--band-db={band}",
            patterns=[r"--band-db \S+: must be from 3 dB \(the input's half-power bandwidth\) to 40 dB"])


def test_the_band_ends_at_a_zero_of_the_input_spectrum_between_grid_points():
    """A 50 Hz second-order system and the thesis's trapezoid pulse on a grid of 8.8 Hz steps: at
    40 dB the band used to run past the spectrum's zero at 250 Hz (to 456 Hz); it ends there."""
    wn = 2 * math.pi * 50.0
    t = np.arange(0.0, 1.0, 5.7e-5)
    pulse = SignalSourceParameters(kind="trapezoid", amplitude=1.0)
    u = np.array([pulse.value(x) for x in t])
    _, y, _ = signal.lsim(signal.TransferFunction([2 * wn**2], [1.0, 0.2 * wn, wn**2]), u, t)
    response = ident.pulse_test(t, u, y, np.linspace(8.77, 8770, 1000), 40.0)
    assert 245 < response.band_end_hz < 260
    assert [round(r.frequency_hz) for r in response.resonances()] == [50]
    assert ident.pulse_test(t, u, y, np.linspace(1, 1000, 1000), 20.0).band_end_hz == 219.0  # as before


# --- 6. P(0) where the estimate is sound -----------------------------------------------------------

@pytest.mark.parametrize("p0", ["inf", "1e-320", "1e308", "1", "nan", "1e15"])
def test_p0_outside_its_sound_range_is_refused(p0, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, "--p0", p0, patterns=[r"--p0 \S+: must be from 1000 to 1e\+14: below,"])


def test_the_exact_projection_takes_the_thesis_p0_and_refuses_p0_beyond_floating_point(capsys, tmp_path):
    args = argparse.Namespace(band_db=20.0, p0=1.0, exact_projection=True, initial="-2,0.93,0")
    assert identify_command._estimator_problems(args) == ([], (-2.0, 0.93, 0.0))
    refused(capsys, tmp_path, "identify", PULSE, "--exact-projection", "--p0", "1e-200",
            patterns=[r"--p0 1e-200: must be from 1e-100 to 1e\+100: the exact projection's estimate does not depend"])


@pytest.fixture(scope="module")
def pulse_record():
    """The pulse test for 0.3 s in-process: its record and its system."""
    system = runner.load(PULSE, ["stop_time=0.3 s"], say=lambda m: None)
    _, result = runner.simulate(system, "in-process")
    return system, result


def test_the_estimate_is_sound_over_the_p0_range_and_the_exact_projection_ignores_p0(pulse_record):
    """Within 1 % of the batch least squares at both ends of P0_RANGE (measured: 0.2 % at 1e3), more
    than 1 % off below it; the exact projection's estimate the same at every P(0) (it used to go on
    dividing rounding noise once P was singular, which made it depend on P(0))."""
    _, result = pulse_record
    y, u = ident.sample(result.time, result["cylinder.v"], 1e-3), ident.sample(result.time, result["valve.i"], 1e-3)
    batch = ident.least_squares(y, u, 1e-3).continuous()

    def off(p0, gain_offset=1.0):
        c = ident.orthogonal_projection(y, u, 1e-3, p0=p0, gain_offset=gain_offset).model.continuous()
        return max(abs(c.natural_frequency_hz / batch.natural_frequency_hz - 1), abs(c.damping_ratio / batch.damping_ratio - 1))

    assert max(off(p0) for p0 in ident.P0_RANGE) < 0.01 < off(10.0)
    exact = [ident.orthogonal_projection(y, u, 1e-3, p0=p0, gain_offset=0).model for p0 in (1e-100, 1.0, 1e6, 1e100)]
    assert all(abs(m.a1 / exact[0].a1 - 1) < 1e-9 and abs(m.a2 / exact[0].a2 - 1) < 1e-9 for m in exact)


def test_the_help_states_the_ranges_the_checks_use(capsys):
    with pytest.raises(SystemExit):
        cli.main(["identify", "--help"])
    shown = " ".join(capsys.readouterr().out.split())
    low, high = ident.BAND_DB_RANGE
    assert f"from {low:g} to {high:g}" in shown and f"at most {ident.MAX_INITIAL_A:g}" in shown
    assert f"from {ident.P0_RANGE[0]:g} to {ident.P0_RANGE[1]:g}" in shown
    assert f"from {ident.EXACT_P0_RANGE[0]:g} to {ident.EXACT_P0_RANGE[1]:g}" in shown


# --- 7. input and output ----------------------------------------------------------------------------

@pytest.mark.parametrize("argv, pattern", [
    (["--output", "valve.i"], r"--output valve\.i: is the input itself \(--input\): the output must be another"),
    (["--output", "signal.y"], r"--output signal\.y: is the same signal as the input valve\.i \(connected "
                               r"signal\.y -> valve\.i\)"),
    (["--output", "cylinder.speed"], r"--output cylinder\.speed: cylinder \(Cylinder\) has no input or output "
                                     r"'speed'; variables: .*\bx, v\b"),
    (["--input", "pump.i"], r"--input pump\.i: no component 'pump' in the scenario; components: signal, valve"),
])
def test_the_output_is_another_variable_of_the_system_than_the_input(argv, pattern, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, *argv, patterns=[pattern])


# --- the other numeric options ---------------------------------------------------------------------

@pytest.mark.parametrize("argv, pattern", [
    (["--estimation-start=-1 s"], r"--estimation-start -1 s: must be from the start time 0 s to before the stop time"),
    (["--estimation-start", "2 s"], r"--estimation-start 2 s: must be from the start time 0 s"),
    (["--estimation-start", "nan s"], r"--estimation-start nan s: 'nan s' is not a finite number"),
    (["--estimation-start", "1e300 s"], r"--estimation-start 1e300 s: .*beyond the range of this tool"),
    (["--current", "1e9 A"], r"--current 1e\+09 A: beyond the valve's rated current 20 mA, .*from -20 mA to 20 mA"),
    (["--current=-1 A"], r"--current -1 A: beyond the valve's rated current"),
    (["--current", "inf A"], r"--current inf A: 'inf A' is not a finite number"),
    (["--estimation-step", "1e300 s"], r"--estimation-step 1e300 s: .*beyond the range of this tool"),
    (["--estimation-step", "0.5 s"], r"--estimation-step 0\.5 s: leaves 3 samples"),
])
def test_identify_refuses_the_other_numeric_options(argv, pattern, capsys, tmp_path):
    refused(capsys, tmp_path, "identify", PULSE, *argv, patterns=[pattern])


@pytest.mark.parametrize("argv, pattern", [
    (["--sections", "0"], r"--sections 0: must be at least 2"),
    (["--sections", "100000"], r"--sections 100000: the MOC's line: sections = 100000: must be <= 10000"),
    (["--fdm-sections", "-3"], r"--fdm-sections -3: must be at least 2"),
    (["--fdm-sections", "100000"], r"--fdm-sections 100000: the FDM's line: sections = 100000: must be <= 10000"),
    (["--length", "nan m"], r"--length nan m: 'nan m' is not a finite number"),
    (["--stop-time", "-1 s"], r"--stop-time -1 s: must be > 0"),
    (["--stop-time", "100 s"], r"--stop-time 100 s: the exact line's inversion .* a stop time of at most 14\.9 s"),
    (["--diameter", "1e15 m"], r"--diameter 1e15 m: the study's inlet flow of 50 in/s over the bore, 9\.97e\+29 "
                               r"m3/s, is beyond the tool's range"),
])
def test_line_study_refuses_the_other_numeric_options(argv, pattern, capsys, tmp_path):
    refused(capsys, tmp_path, "line-study", *argv, patterns=[pattern])


# --- 8. an FDM step that cannot resolve the study ---------------------------------------------------

@pytest.mark.parametrize("argv, pattern", [
    (["--fdm-step", "1s"], r"--fdm-step 1s: the FDM is unstable at a step of 1 s: \(c0 dt/dx\)\^2 \+ 2 R dt A/rho = "
                           r"7\.694e\+05 must stay below 4 .*a step of at most 0\.00218 s"),
    (["--fdm-step", "1s"], r"--fdm-step 1s: the FDM's step of 1 s is longer than the stop time 0\.15 s"),
    (["--fdm-step", "2 ms"], r"--fdm-step 2 ms: the FDM's step of 0\.002 s does not resolve the line's period 4L/c0 = "
                             r"0\.01824 s in 10 steps; a step of at most 0\.00182 s"),
])
def test_an_fdm_step_that_cannot_resolve_the_study_is_refused(argv, pattern, capsys, tmp_path):
    refused(capsys, tmp_path, "line-study", *argv, patterns=[pattern])


@pytest.mark.parametrize("fdm_sections, diameter, grows", [(16, 0.125, True), (8, 0.05, True), (4, 0.02, True),
                                                            (16, 0.02, True), (4, 0.125, False), (2, 0.125, False)])
def test_the_fdm_stability_limit_is_where_the_fdm_diverges(fdm_sections, diameter, grows):
    """Just inside the limit the thesis's FDM stays bounded over 400 steps; 5 % beyond it, it grows,
    but with 2 and 4 sections, whose few nodes lack the shortest wave (they hold to 5 and 20 %
    beyond: the limit is on the safe side there)."""
    from models.line.fdm import fdm_line

    inch = 0.0254
    study = line_study_report.Study(fdm_sections=fdm_sections, diameter=diameter * inch, fdm_step=1e-9)
    line = study.line(fdm_sections)
    a = (line.wave_speed * fdm_sections / study.length) ** 2
    b = 2 * line.resistance * line.area / line.density
    limit = 8 / (b + math.sqrt(b * b + 16 * a))
    flow = study.inlet_velocity * line.area
    steady = line.resistance * study.length * flow  # the pressure the inlet settles at
    peaks = []
    for dt in (0.98 * limit, 1.05 * limit):
        issues = line_study_report.Study(fdm_sections=fdm_sections, diameter=diameter * inch, fdm_step=dt,
                                         stop_time=400 * dt)._fdm_issues()
        assert any("unstable" in issue.text for issue in issues) == (dt > limit)
        with np.errstate(all="ignore"):
            _, p, _ = fdm_line(line, flow, 0.0, dt, 400 * dt)
        peaks.append(np.max(np.abs(p[-50:])) / steady if np.all(np.isfinite(p)) else math.inf)
    assert peaks[0] < 10 and (peaks[1] > 10) == grows


# --- 9. the option the user gave, never the study's own scenario; no RuntimeWarning -------------------

@pytest.mark.parametrize("argv, pattern", [
    (["--length", "1e15m"], r"--length 1e15m: the MOC's line cannot run: one section's friction R\*dx/2 = .*no count "
                            r"up to 10000 sections is enough"),
    (["--diameter", "1e-15m"], r"--diameter 1e-15m: the MOC's line cannot run"),
    (["--diameter", "1e-15m"], r"--diameter 1e-15m: the FDM is unstable"),
    (["--diameter", "0.3 mm"], r"--diameter 0\.3 mm: the MOC's line: sections = 16: one section's friction .* use at "
                               r"least 20 sections"),
    (["--sections", "4", "--diameter", "0.3 mm"], r"--sections 4: the MOC's line: sections = 4: .* use at least 20"),
    (["--length", "1e-15m"], r"--length 1e-15m: the MOC's 16 sections take a step"),
])
def test_line_problems_name_the_option_the_user_gave(argv, pattern, capsys, tmp_path):
    err = refused(capsys, tmp_path, "line-study", *argv, patterns=[pattern])
    assert "components." not in err


def test_a_problem_of_the_study_s_own_scenario_is_reported_at_the_option():
    args = argparse.Namespace(**{o.lstrip("-").replace("-", "_"): v for o, v in line_study_command.DEFAULTS.items()})
    args.diameter = "0.2 mm"
    found = line_study_command._located(args, ScenarioError([
        Problem(Location("line study (steady friction)", None, "components.line.parameters.sections"), "too few"),
        Problem(Location("line study (steady friction)", None, "components.source.parameters.flow"), "too much")]))
    assert [str(p) for p in found.problems] == [
        "--sections 16: the MOC's scenario rejects it: too few",
        "--diameter 0.2 mm: the MOC's scenario rejects it: too much"]


# --- 10. bode.png -----------------------------------------------------------------------------------

def _bode(system, result, output="cylinder.v"):
    """``bode.png``'s figure of a record, drawn as ``identify`` draws it."""
    t, u, y = result.time, result["valve.i"], result[output]
    response = ident.pulse_test(t, u, y)
    block, curves = linear_block(system, output, float(np.max(np.abs(u))), response.frequency_hz)
    block.update(identify_report._offset(response, curves, system, u, "A"))
    summary = {"units": {"output": "m/s" if output.endswith("v") else "m", "input": "A"}, "output": output,
               "input": "valve.i", "pulse_test": {"band_db": 20.0}, "linear_models": block}
    return identify_report.bode_figure(response, curves, response.resonances(), summary, "heading"), block


def _outside(fig) -> list[str]:
    """The texts out of place: an axes' label not inside its axes, a figure's note over an axes or
    its legend."""
    renderer = fig.canvas.get_renderer()
    found = []
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        for text in ax.texts:
            e = text.get_window_extent(renderer)
            if e.x0 < box.x0 - 0.5 or e.x1 > box.x1 + 0.5 or e.y0 < box.y0 - 0.5 or e.y1 > box.y1 + 0.5:
                found.append(text.get_text())
    taken = [ax.get_window_extent(renderer) for ax in fig.axes]
    taken += [ax.get_legend().get_window_extent(renderer) for ax in fig.axes if ax.get_legend()]
    found += [t.get_text() for t in fig.texts if any(t.get_window_extent(renderer).overlaps(b) for b in taken)]
    return found


LONG = ["line_a.length=200 in", "line_b.length=200 in", "signal.amplitude=20 mA"]


@pytest.mark.parametrize("output, sets", [("cylinder.v", []), ("cylinder.x", []), ("cylinder.v", LONG)])
def test_every_label_of_the_bode_plot_is_inside_its_axes(output, sets, pulse_record):
    """The 10-inch pulse test's resonance label used to stick out of the top; the 200-inch one's
    resonances at 190 and 200 Hz sit at the right edge of its grid (up to 219 Hz)."""
    if sets:
        system = runner.load(PULSE, ["stop_time=0.3 s", *sets], say=lambda m: None)
        pulse_record = (system, runner.simulate(system, "in-process")[1])
    fig, block = _bode(*pulse_record, output)
    try:
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        assert any("zeta" in t for t in texts) and any("band end" in t for t in texts) == (not sets)
        assert not _outside(fig)
    finally:
        identify_report.pyplot().close(fig)


def test_the_bode_plot_explains_the_low_frequency_offset(pulse_record):
    """From every pressure at zero gauge with the 10 mA pulse the pulse test sits 2.8 dB below the
    linear models (measured -2.76 dB), and the figure says why; started at Ps/2 with a 1 mA pulse,
    the operating point and the small signal the models assume, it agrees within 0.5 dB (measured
    +0.17 dB) and needs no note."""
    fig, block = _bode(*pulse_record)
    notes = [t.get_text() for t in fig.texts]
    identify_report.pyplot().close(fig)
    assert -3.5 < block["low_frequency_offset_db"] < -2.0
    assert "Ps/2 = 1.72 MPa" in block["offset_note"] and "starts at 0 MPa" in block["offset_note"]
    assert block["offset_note"] in [" ".join(n.split()) for n in notes]  # on the figure, beside the title
    system = runner.load(PULSE, ["stop_time=0.3 s", "signal.amplitude=1 mA", *AT_PS2], say=lambda m: None)
    _, result = runner.simulate(system, "in-process")
    fig, block = _bode(system, result)
    identify_report.pyplot().close(fig)
    assert abs(block["low_frequency_offset_db"]) < 0.5 and "offset_note" not in block


# --- 11. the exact line -----------------------------------------------------------------------------

def test_the_exact_line_starts_at_its_jump_without_an_artefact():
    """The inlet pressure jumps to Z0 Q at t = 0: its first samples are there and rise smoothly
    (the inversion used to give the jump's midpoint, 0.59 of 1.18 MPa, then smear the next ones)."""
    study = line_study_report.Study(stop_time=0.02)
    base = study.line()
    flow = study.inlet_velocity * base.area
    jump = base.density * base.wave_speed / base.area * flow
    exact = line_study_report._exact(study, base, flow)
    first = exact["p_in"][:20]
    assert np.all(np.isfinite(first)) and exact["t"][0] == 0.0
    assert abs(first[0] / jump - 1) < 0.01
    assert np.all(np.diff(first) >= 0) and first[-1] < 1.05 * jump
    assert np.all(np.isfinite(exact["p_mid"])) and np.max(np.abs(exact["p_mid"][:20])) < 1e-3 * jump
