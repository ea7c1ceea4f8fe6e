"""Pulse testing and parameter estimation on known systems, then on the co-simulation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import signal

from conftest import INCH, SCENARIOS
from models import CylinderParameters, LineParameters, ServovalveParameters, SignalSourceParameters
from models.linear import lumped_mass_model
from orchestrator import cli
from orchestrator.analyses.system_identification import DiscreteModel, least_squares, orthogonal_projection, pulse_test

FN, ZETA, GAIN = 50.0, 0.1, 2.0
WN = 2 * math.pi * FN
SECOND_ORDER = signal.TransferFunction([GAIN * WN**2], [1.0, 2 * ZETA * WN, WN**2])


@pytest.fixture(scope="module")
def pulse_record():
    """The analytic second-order system's response to the Appendix H pulse (20 us samples, 1 s)."""
    t = np.arange(0.0, 1.0, 2e-5)
    pulse = SignalSourceParameters(kind="trapezoid", amplitude=1.0)
    u = np.array([pulse.value(x) for x in t])
    _, y, _ = signal.lsim(SECOND_ORDER, u, t)
    return t, u, y


def _compare(response, exact, up_to):
    keep = response.trusted & (response.frequency_hz <= up_to)
    assert keep.sum() > 100 and response.frequency_hz[keep].max() >= up_to - 1
    magnitude = np.abs(response.magnitude_db[keep] - 20 * np.log10(np.abs(exact[keep])))
    phase = np.abs(response.phase_deg[keep] - np.degrees(np.unwrap(np.angle(exact[keep]))))
    return magnitude.max(), phase.max()


def test_pulse_test_recovers_a_known_second_order_system(pulse_record):
    """Within 0.5 dB and 3 degrees up to twice the natural frequency; f_n and zeta from the
    half-power width within 2 % (measured: 1e-4 dB, 1e-9 deg, 0.001 % and 0.002 %)."""
    t, u, y = pulse_record
    response = pulse_test(t, u, y, np.linspace(0.5, 400, 800))
    _, exact = SECOND_ORDER.freqresp(2 * np.pi * response.frequency_hz)
    magnitude, phase = _compare(response, exact, 2 * FN)
    assert magnitude < 0.5 and phase < 3.0
    (peak,) = response.resonances()
    assert peak.natural_frequency_hz == pytest.approx(FN, rel=0.02)
    assert peak.damping_ratio == pytest.approx(ZETA, rel=0.02)
    assert not response.integrating


def test_pulse_test_of_an_integrating_output(pulse_record):
    """Position = integral of the velocity: Appendix I's correction gives G/s, same tolerances."""
    t, u, y = pulse_record
    x = np.concatenate([[0.0], np.cumsum(np.diff(t) * (y[1:] + y[:-1]) / 2)])
    response = pulse_test(t, u, x, np.linspace(0.5, 400, 800))
    assert response.integrating and response.integrator_gain == pytest.approx(GAIN, rel=1e-6)
    _, exact = SECOND_ORDER.freqresp(2 * np.pi * response.frequency_hz)
    magnitude, phase = _compare(response, exact / (2j * np.pi * response.frequency_hz), 2 * FN)
    assert magnitude < 0.5 and phase < 3.0
    (peak,) = response.resonances()
    assert peak.natural_frequency_hz == pytest.approx(FN, rel=0.02)


def test_a_step_test_is_differentiated_into_a_pulse_test():
    """A unit step into the second-order system: same 0.5 dB / 3 degree agreement (the band is
    wide: the step's derivative is an impulse)."""
    t = np.arange(0.0, 1.0, 2e-5)
    u = (t >= 0.01).astype(float)
    _, y, _ = signal.lsim(SECOND_ORDER, u, t)
    response = pulse_test(t, u, y, np.linspace(0.5, 400, 800))
    _, exact = SECOND_ORDER.freqresp(2 * np.pi * response.frequency_hz)
    magnitude, phase = _compare(response, exact, 2 * FN)
    assert magnitude < 0.5 and phase < 3.0


def test_trusted_band_ends_where_the_input_spectrum_falls_20_db(pulse_record):
    t, u, y = pulse_record
    response = pulse_test(t, u, y, np.linspace(1, 1000, 1000))
    level = response.input_level_db
    assert response.band_end_hz is not None
    k = int(np.searchsorted(response.frequency_hz, response.band_end_hz))
    assert level[k] < -20 <= level[k - 1] and np.all(response.trusted[:k]) and not np.any(response.trusted[k:])
    assert 150 < response.band_end_hz < 300  # the 2/2/2 ms trapezoid's spectrum


TRUE = DiscreteModel(-1.43, 0.88, 0.0745, 1e-3)  # the thesis's estimate, eq 115


def _step_data():
    u = np.where(np.arange(300) >= 1, 5.0, 0.0)
    return TRUE.simulate(u), u


def test_orthogonal_projection_converges_on_noise_free_data():
    """Within 1 % of the true parameters (measured: 2e-6); the exact projection of Appendix J's
    program (gain offset 0) as well; the iteration history starts at the initial estimate."""
    y, u = _step_data()
    for offset in (1.0, 0.0):
        estimate = orthogonal_projection(y, u, 1e-3, gain_offset=offset)
        for got, true in zip((estimate.model.a1, estimate.model.a2, estimate.model.b), (TRUE.a1, TRUE.a2, TRUE.b)):
            assert got == pytest.approx(true, rel=0.01)
        assert estimate.history.shape == (len(y) - 1, 3)
        assert tuple(estimate.history[0]) == (-2.0, 0.93, 0.0)
    batch = least_squares(y, u, 1e-3)
    assert (batch.a1, batch.a2, batch.b) == pytest.approx((TRUE.a1, TRUE.a2, TRUE.b), rel=1e-9)


@pytest.mark.parametrize("noise, tolerance", [(0.001, 0.01), (0.01, 0.15)])
def test_orthogonal_projection_with_noise_stays_bounded(noise, tolerance):
    """Output noise of 0.1 % (1 %) of the peak: over five seeds the coefficients stay within
    1 % (15 %) of the truth (measured worst: 0.4 % and 13 %; a step's excitation ends with its
    transient, and equation-error estimates are biased by output noise), and the estimate never
    leaves a band of 3x the true values."""
    y, u = _step_data()
    for seed in range(5):
        noisy = y + noise * np.max(y) * np.random.default_rng(seed).standard_normal(len(y))
        estimate = orthogonal_projection(noisy, u, 1e-3)
        got = np.array([estimate.model.a1, estimate.model.a2, estimate.model.b])
        true = np.array([TRUE.a1, TRUE.a2, TRUE.b])
        assert np.all(np.abs(got / true - 1) < tolerance)
        assert np.all(np.abs(estimate.history[1:]) <= 3 * np.abs(true) + 2.0)


def test_continuous_form_is_the_thesis_eq_116():
    """Eq 115 -> eq 116 (impulse invariance at 1 ms): 86380.6 / (s^2 + 127.8 s + 499698.6); the
    thesis rounded its coefficients (0.03 % on the constant term)."""
    c = TRUE.continuous()
    assert c.numerator[0] == pytest.approx(86380.6, rel=1e-4)
    assert c.denominator[1] == pytest.approx(127.8, rel=1e-3)
    assert c.denominator[2] == pytest.approx(499698.6, rel=5e-4)


def test_impulse_invariance_round_trip():
    """A continuous second-order system sampled by impulse invariance maps back to itself."""
    h, alpha, beta_ = 1e-3, 40.0, 600.0
    cz = math.exp(-alpha * h)
    discrete = DiscreteModel(-2 * cz * math.cos(beta_ * h), cz * cz, 3.0 * h * cz * math.sin(beta_ * h), h)
    c = discrete.continuous()
    assert c.numerator[0] == pytest.approx(3.0 * beta_, rel=1e-12)
    assert c.denominator == pytest.approx((1.0, 2 * alpha, alpha**2 + beta_**2), rel=1e-12)


def test_thesis_eq_111_is_the_200_inch_system_at_20_mA():
    """Eq 111, 19165.8 / (s^2 + 91.1 s + 115838.1) in in/s per mA, is said to be the 10-inch
    system at 5 mA; its numbers are the 200-inch lines' at 20 mA (0.1 %)."""
    line = LineParameters(length=200 * INCH)
    model = lumped_mass_model(ServovalveParameters(), line, line, CylinderParameters(), 20e-3)
    tf = model.velocity()
    assert tf.num[-1] / INCH / 1000 == pytest.approx(19165.8, rel=1e-3)
    assert tf.den[1] == pytest.approx(91.1, rel=1e-3)
    assert tf.den[2] == pytest.approx(115838.1, rel=1e-3)


def _identify(tmp_path, *args):
    out = tmp_path / "id"
    assert cli.main(["identify", str(SCENARIOS / "pulse_test.yaml"), "--out", str(out), *args]) == 0
    return out, json.loads((out / "identified.json").read_text())


def test_identify_the_10_inch_pulse_test(tmp_path, fmu_dir):
    """The co-simulated pulse test resonates at the hydraulic natural frequency of the linear
    theory (109.95 Hz; within 2 %); the files the issue names are written."""
    out, found = _identify(tmp_path)
    for name in ("frequency_response.csv", "identified.json", "bode.png", "estimation.png", "linear_vs_cosim.png",
                 "results.csv", "run.json", "plot.png", "estimation_history.csv"):
        assert (out / name).is_file(), name
    header = (out / "frequency_response.csv").read_text().splitlines()[0]
    assert header == "frequency_hz,magnitude_db,phase_deg"
    data = np.loadtxt(out / "frequency_response.csv", delimiter=",", skiprows=1)
    assert data[:, 0].max() < found["pulse_test"]["band_end_hz"]
    for key in ("natural_frequency_hz", "damping_ratio", "discrete", "continuous"):
        assert found[key] is not None
    assert set(found["continuous"]) == {"numerator", "denominator"}
    strongest = max(found["pulse_test"]["resonances"], key=lambda r: r["peak_db"])
    assert strongest["frequency_hz"] == pytest.approx(found["linear_models"]["lumped_mass"]["natural_frequency_hz"],
                                                      rel=0.02)
    assert found["natural_frequency_hz"] == pytest.approx(strongest["frequency_hz"], rel=0.03)


def test_pulse_testing_the_200_inch_system_shows_the_line_resonance(tmp_path, fmu_dir):
    """The 200-inch system resonates near c0/(2L), about 110 Hz, as the thesis reports (within
    5 %: the line's modes couple with the load), besides its hydraulic mode, which the four-pole
    network model predicts (within 5 %)."""
    out, found = _identify(tmp_path, "--set", "line_a.length=200 in", "--set", "line_b.length=200 in",
                           "--set", "signal.amplitude=20 mA")
    c0 = math.sqrt(1.5e5 * 6894.757293168361 / (0.78e-4 * 4.4482216152605 / INCH**4))
    half_wave = c0 / (2 * 200 * INCH)
    frequencies = [r["frequency_hz"] for r in found["pulse_test"]["resonances"]]
    assert any(abs(f / half_wave - 1) < 0.05 for f in frequencies), (frequencies, half_wave)
    laminar = found["linear_models"]["laminar_lines"]["peak_frequency_hz"]
    assert min(frequencies) == pytest.approx(laminar, rel=0.05)


def test_identify_with_the_thesis_estimator_settings(tmp_path, fmu_dir):
    """Appendix J's exact projection with P(0) = I runs and records its settings and history."""
    out, found = _identify(tmp_path, "--exact-projection", "--p0", "1", "--initial=-2,0.93,0.03",
                           "--estimation-start", "1 ms")
    assert "gain offset 0" in found["estimation"]["method"] and "P(0) = 1 I" in found["estimation"]["method"]
    history = np.loadtxt(out / "estimation_history.csv", delimiter=",", skiprows=1)
    assert tuple(history[0, 1:]) == (-2.0, 0.93, 0.03) and np.all(np.isfinite(history))


def test_identify_rejects_unknown_variables(tmp_path, capsys, fmu_dir):
    assert cli.main(["identify", str(SCENARIOS / "pulse_test.yaml"), "--out", str(tmp_path / "x"),
                     "--output", "cylinder.speed", "--fmax", "10 s"]) == 2
    err = capsys.readouterr().err
    assert "--fmax 10 s: '10 s' has the dimension" in err
    assert cli.main(["identify", str(SCENARIOS / "pulse_test.yaml"), "--out", str(tmp_path / "x"),
                     "--output", "cylinder.speed"]) == 2
    assert "--output cylinder.speed: cylinder (Cylinder) has no input or output 'speed'" in capsys.readouterr().err
    assert cli.main(["identify", str(SCENARIOS / "pulse_test.yaml"), "--out", str(tmp_path / "x"),
                     "--estimation-step", "0.5 s"]) == 2
    assert "leaves 3 samples between 0 s and the stop time 1 s" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_step_test_of_the_co_simulation_gives_the_linear_theory(tmp_path, fmu_dir):
    """5 mA step, 10-inch lines: the step test's resonance has the lumped-mass theory's natural
    frequency (within 2 %; measured 108.7 against 110.0 Hz) and damping (within 15 %; measured
    0.074 against 0.068): in a step the valve stays open at the current the theory linearises at."""
    out = tmp_path / "step"
    assert cli.main(["identify", str(SCENARIOS / "step_response.yaml"), "--out", str(out)]) == 0
    found = json.loads((out / "identified.json").read_text())
    assert found["pulse_test"]["step_input"]
    strongest = max(found["pulse_test"]["resonances"], key=lambda r: r["peak_db"])
    lumped = found["linear_models"]["lumped_mass"]
    assert strongest["frequency_hz"] == pytest.approx(lumped["natural_frequency_hz"], rel=0.02)
    assert strongest["damping_ratio"] == pytest.approx(lumped["damping_ratio"], rel=0.15)
