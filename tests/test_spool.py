"""The servovalve's spool (models/valve/spool.py): its frequency response against the analytic transfer
functions, the 10-inch system with a 100 Hz spool against the linearised network, the hysteresis
loop, the null bias, the stroke limit, the thesis's arithmetic kept bit for bit, bad parameters,
and the spool-bandwidth sweep."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from scipy import optimize, signal

from conftest import SCENARIOS
from models import CylinderParameters, ParameterError, Servovalve, ServovalveParameters, SignalSourceParameters
from models.linear import lumped_mass_model, network_response, operating_point
from models.valve.spool import spool_transfer, valve_spool
from orchestrator import cli
from orchestrator.analyses.system_identification import FrequencyResponse, pulse_test
from orchestrator.core import runner

H = 5.7e-5
"""[s] the Courant step of the 10-inch line in 4 sections."""
KI, RATED = ServovalveParameters().spool_gain, ServovalveParameters().rated_current


def valve_x(params: dict, currents: np.ndarray, h: float) -> np.ndarray:
    """The Servovalve model alone (ports on matched lines at 1 MPa), current ``currents[k]`` held over
    step ``k``: ``x_v`` at every communication point, from the start (centred) on."""
    valve = Servovalve(ServovalveParameters(**params))
    valve.c_A = valve.c_B = 1e6
    valve.i = currents[0]
    valve.start(0.0)
    x = np.empty(len(currents))
    x[0] = valve.x_v
    for k in range(len(currents) - 1):
        valve.i = currents[k]
        valve.step(k * h, h)
        x[k + 1] = valve.x_v
    return x


def spool_x(params: dict, currents: np.ndarray, h: float) -> np.ndarray:
    """The same from the spool object alone (faster, for long records)."""
    spool = valve_spool(ServovalveParameters(**params).check())
    x = np.empty(len(currents))
    x[0] = spool.start(currents[0])
    for k in range(len(currents) - 1):
        x[k + 1] = spool.advance(currents[k], h)[1]
    return x


SPOOLS = {
    "first-order-1.6ms": {"spool_dynamics": "first_order", "spool_time_constant": 1.6e-3},
    "second-order-100Hz-0.7": {"spool_dynamics": "second_order", "spool_natural_frequency": 100.0, "spool_damping": 0.7},
    "second-order-100Hz-0.3": {"spool_dynamics": "second_order", "spool_natural_frequency": 100.0, "spool_damping": 0.3},
}


def corner_hz(params: dict) -> float:
    return (1 / (2 * math.pi * params["spool_time_constant"]) if params["spool_dynamics"] == "first_order"
            else params["spool_natural_frequency"])


def spool_pulse_test(params: dict, h: float, duration: float = 0.06):
    """A 2 mA trapezoid pulse (0.5 ms rise, hold and fall: its spectrum is within 20 dB of its
    zero-frequency value to about 800 Hz) through the valve's spool: the pulse-tested response
    ``x_v/(K_i i)`` up to twice the corner frequency, and the frequencies."""
    pulse = SignalSourceParameters(kind="trapezoid", amplitude=2e-3, rise_time=5e-4, hold_time=5e-4, fall_time=5e-4)
    t = h * np.arange(round(duration / h) + 1)
    u = np.array([pulse.value(x) for x in t])
    x = valve_x(params, u, h)
    f = np.linspace(2.0, 2 * corner_hz(params), 200)
    response = pulse_test(t, KI * u, x, f, integrating=False)
    assert response.trusted.all()
    return response, f


def errors(response: FrequencyResponse, exact: np.ndarray) -> tuple[float, float]:
    """Largest magnitude [dB] and phase [deg] differences."""
    magnitude = np.abs(response.magnitude_db - 20 * np.log10(np.abs(exact)))
    phase = np.abs(response.phase_deg - np.degrees(np.unwrap(np.angle(exact))))
    return float(magnitude.max()), float(phase.max())


@pytest.mark.parametrize("params", SPOOLS.values(), ids=SPOOLS.keys())
def test_spool_frequency_response_is_the_analytic_transfer_function(params):
    """Pulse-tested through the Servovalve model at a 2 us step, x_v/(K_i i) is within 0.1 dB and
    1 degree of S(jw) = 1/(tau s + 1) or w^2/(s^2 + 2 zeta w s + w^2) up to twice the corner
    frequency. The current is held over each step, which adds the hold's lag w h/2 (0.072 degrees
    at 200 Hz here); measured: 2e-6 dB (2.5e-4 dB for damping 0.3, whose ring the 60 ms record
    cuts at 1e-5) and 0.071-0.072 degrees, the hold's lag."""
    response, f = spool_pulse_test(params, 2e-6)
    num, den = spool_transfer(ServovalveParameters(**params))
    _, exact = signal.freqs(num, den, 2 * np.pi * f)
    magnitude, phase = errors(response, exact)
    assert magnitude < 0.1 and phase < 1.0
    assert phase == pytest.approx(np.degrees(2 * np.pi * f[-1] * 2e-6 / 2), rel=0.05)  # the hold, nothing else


@pytest.mark.parametrize("params", SPOOLS.values(), ids=SPOOLS.keys())
def test_spool_at_the_line_step_is_its_exact_zero_order_hold_discretisation(params):
    """At the 10-inch line's 57 us step the pulse test gives S's zero-order-hold equivalent
    (scipy's cont2discrete, at z = exp(jwh)) to 1e-9 dB and 1e-8 degrees (measured: 2e-12 dB,
    1.4e-11 degrees): the spool is integrated exactly over the step. Against the continuous S(jw)
    the hold's lag w h/2 shows, 2.05 degrees at 200 Hz (the reason the test above takes a 2 us
    step)."""
    response, f = spool_pulse_test(params, H, duration=0.25)
    num, den = spool_transfer(ServovalveParameters(**params))
    numd, dend, _ = signal.cont2discrete((num, den), H, method="zoh")
    _, held = signal.freqz(numd.ravel(), dend, worN=2 * np.pi * f * H)
    magnitude, phase = errors(response, held)
    assert magnitude < 1e-9 and phase < 1e-8
    _, exact = signal.freqs(num, den, 2 * np.pi * f)
    lag = np.degrees(np.unwrap(np.angle(exact))) - response.phase_deg
    assert lag[-1] == pytest.approx(np.degrees(2 * np.pi * f[-1] * H / 2), rel=0.02)


def offset_pulse_test(overrides: list[str]):
    """The 10-inch seed system (pulse_test.yaml's) at 5 mA with a 1 mA trapezoid pulse at 0.2 s,
    through the FMUs: the pulse test of the deviations from the operating point (the start's
    transient has decayed to 1e-4 by then), and the linear network at 5 mA, both as resonances
    on the same grid."""
    i0, start = 5e-3, 0.2
    system = runner.load(SCENARIOS / "pulse_test.yaml", ["signal.offset=5 mA", "signal.amplitude=1 mA",
                                                         f"signal.start_time={start} s", "stop_time=0.45 s",
                                                         *overrides], say=lambda m: None)
    _, result = runner.simulate(system)
    t, u, v = result.time, result["valve.i"], result["cylinder.v"]
    k = int(np.searchsorted(t, start)) - 1  # the last sample before the pulse
    assert u[k] == i0
    f = np.arange(20.0, 300.0, 0.1)
    cosim = pulse_test(t[k:] - t[k], u[k:] - i0, v[k:] - v[k], f, integrating=False)
    measured = min(cosim.resonances(), key=lambda r: r.frequency_hz)  # the hydraulic mode
    from orchestrator.analyses.linear_models import servo_parts

    parts = servo_parts(system)
    g = parts.network(i0, f, "laminar")
    network = FrequencyResponse(f, g, np.zeros(len(f)), np.ones(len(f), bool), None, False)
    linear = min(network.resonances(), key=lambda r: r.frequency_hz)
    return measured, linear


@pytest.fixture(scope="module")
def static_offset_pulse(fmu_dir):
    return offset_pulse_test([])


def test_10_inch_system_with_a_100_Hz_spool_resonates_as_the_linear_network(static_offset_pulse):
    """10-inch system, second-order spool of 100 Hz and damping 0.7: the pulse test about 5 mA
    resonates at the frequency and with the (half-power) damping of the linearised network with
    laminar lines and the spool's S(s), within 2 % (measured: 108.52 against 108.27 Hz, 0.23 %;
    damping 0.0769 against 0.0764, 0.7 %). The spool's own effect, against the static spool, is the
    network's within 20 % (measured: -0.73 against -0.70 Hz; +0.0039 against +0.0036)."""
    spool = ["valve.spool_dynamics=second_order", "valve.spool_natural_frequency=100 Hz", "valve.spool_damping=0.7"]
    measured, linear = offset_pulse_test(spool)
    assert measured.frequency_hz == pytest.approx(linear.frequency_hz, rel=0.02)
    assert measured.damping_ratio == pytest.approx(linear.damping_ratio, rel=0.02)
    static, static_linear = static_offset_pulse
    assert measured.frequency_hz - static.frequency_hz == pytest.approx(
        linear.frequency_hz - static_linear.frequency_hz, rel=0.2)
    assert measured.damping_ratio - static.damping_ratio == pytest.approx(
        linear.damping_ratio - static_linear.damping_ratio, rel=0.2)
    assert linear.frequency_hz < static_linear.frequency_hz - 0.5  # the spool's lag lowers the resonance


def triangle_loop(params: dict, amplitude: float, slope: float, h: float) -> np.ndarray:
    """Width [A] of the spool's loop in one period of a triangle current (+-amplitude at slope
    [A/s], from 0 upwards), along the current at x_v = -K_i a/2, 0, +K_i a/2: the falling branch's
    current less the rising one's at each level (x_v after a step set against the current held
    over it)."""
    quarter = round(amplitude / slope / h)
    ramp = np.linspace(0.0, amplitude, quarter + 1)
    i = np.concatenate([ramp, ramp[::-1][1:], -ramp[1:], -ramp[::-1][1:], ramp[1:]])  # 0 up, down, up to +a
    x = spool_x(params, i, h)[1:]
    i = i[:-1]
    rising = slice(3 * quarter, 5 * quarter)   # -a up to +a (the second half of the period and on)
    falling = slice(quarter, 3 * quarter)      # +a down to -a
    levels = KI * amplitude * np.array([-0.5, 0.0, 0.5])
    up = np.interp(levels, x[rising], i[rising])
    down = np.interp(levels, x[falling][::-1], i[falling][::-1])
    return up - down


def test_a_static_spool_s_hysteresis_loop_has_the_set_width():
    """A triangle of +-10 mA through a static spool with 0.6 mA hysteresis: the loop's width is
    0.6 mA at every level (within 1e-12 of the width: the branches are straight)."""
    width = triangle_loop({"hysteresis": 0.6e-3}, 10e-3, 10e-3, 1e-3)
    np.testing.assert_allclose(width, 0.6e-3, rtol=1e-12)


def test_a_slow_triangle_through_a_second_order_spool_gives_the_set_width():
    """A slow triangle (+-10 mA at 0.5 mA/s) through a 100 Hz, damping 0.7 spool with 0.6 mA
    hysteresis: a loop of the set width within 1 % (measured: +0.29 %, the spool's ramp lag
    2 zeta/w_n = 2.2 ms less half a step, on either branch); less the loop the lag alone makes
    (hysteresis 0), the width within 1e-6 of the set one (measured: 2e-16)."""
    spool = {"spool_dynamics": "second_order", "spool_natural_frequency": 100.0, "spool_damping": 0.7}
    width = triangle_loop({**spool, "hysteresis": 0.6e-3}, 10e-3, 0.5e-3, 1e-3)
    lag = triangle_loop(spool, 10e-3, 0.5e-3, 1e-3)
    np.testing.assert_allclose(width, 0.6e-3, rtol=0.01)
    assert np.all(width > 0.6e-3)
    np.testing.assert_allclose(width - lag, 0.6e-3, rtol=1e-6)


@pytest.mark.parametrize("dynamics", ["static", "second_order"])
def test_the_spool_is_centred_at_the_null_bias(dynamics):
    """null_bias 2.5 mA (the thesis's rig needed 2.4-2.6 mA): held at 2.5 mA the spool stays
    centred (x_v = 0 exactly) and a blocked valve passes no flow; at 2.5 mA +- 3 mA it settles at
    +-3 mA's position (1e-12)."""
    params = {"null_bias": 2.5e-3, "spool_dynamics": dynamics}
    held = valve_x(params, np.full(2000, 2.5e-3), H)
    assert np.all(held == 0.0)
    for current, expected in ((5.5e-3, 3e-3), (-0.5e-3, -3e-3)):
        assert valve_x(params, np.full(2000, current), H)[-1] == pytest.approx(KI * expected, rel=1e-12)
    valve = Servovalve(ServovalveParameters(**params))
    valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = 2.5e-3, 1e6, 2e6, 1e10, 1e10
    valve.p_A, valve.p_B = 1e6, 2e6
    valve.start(0.0)
    for n in range(200):
        valve.step(n * H, H)
    assert valve.q_A == 0.0 and valve.q_B == 0.0


def test_the_null_bias_shifts_the_linear_operating_point():
    """The linear models see the spool opening K_x |i - i_0|: at i_0 + 5 mA the operating point of
    the biased valve is the unbiased one's at 5 mA (1e-12)."""
    cylinder = CylinderParameters()
    biased = operating_point(ServovalveParameters(null_bias=2.5e-3), cylinder, 7.5e-3)
    plain = operating_point(ServovalveParameters(), cylinder, 5e-3)
    assert biased.flow_gain == pytest.approx(plain.flow_gain, rel=1e-12)
    assert biased.flow_pressure == pytest.approx(plain.flow_pressure, rel=1e-12)


def step_response(zeta: float, wn: float, c: float, t: np.ndarray) -> np.ndarray:
    """Under-damped second-order response to a step ``c`` from rest at 0."""
    wd = wn * math.sqrt(1 - zeta**2)
    return c * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))


def test_the_stroke_stops_the_spool_and_holds_it_while_pushed():
    """A 25 mA step (beyond the rated 20 mA) into a spool of damping 0.2, stroke at the rated
    position (the default): x_v overshoots onto the stop and stays there, never past it."""
    params = {"spool_dynamics": "second_order", "spool_natural_frequency": 100.0, "spool_damping": 0.2}
    x = valve_x(params, np.full(600, 25e-3), H)
    stop = KI * RATED
    assert x.max() == stop
    first = int(np.argmax(x == stop))
    assert 0 < first < 100 and np.all(x[first:] == stop)


def test_the_spool_leaves_the_stop_from_rest_at_the_contact_time():
    """Stroke 1.2 times the rated position, damping 0.2, a step to the rated current: the spool
    follows the free step response to the stop (contact at the analytic time), is stopped there
    (velocity zeroed) and moves back from rest towards its command: x_v equals that piecewise
    analytic motion within 1e-9 of the stroke."""
    zeta, fn = 0.2, 100.0
    wn, c = 2 * math.pi * fn, KI * RATED
    stroke = 1.2 * c
    params = {"spool_dynamics": "second_order", "spool_natural_frequency": fn, "spool_damping": zeta,
              "spool_stroke": stroke}
    x = valve_x(params, np.full(800, RATED), H)
    t = H * np.arange(len(x))
    peak = math.pi / (wn * math.sqrt(1 - zeta**2))
    contact = optimize.brentq(lambda s: step_response(zeta, wn, c, np.array([s]))[0] - stroke, 0.0, peak, xtol=1e-15)
    free = step_response(zeta, wn, c, t)
    after = c + (stroke - c) * (1 - step_response(zeta, wn, 1.0, t - contact))
    expected = np.where(t < contact, free, after)
    assert np.max(np.abs(x - expected)) < 1e-9 * stroke
    assert x.max() <= stroke


def triangle(n: int, period: int) -> float:
    """-1 to 1, in exact floating-point arithmetic (no libm, so the same bits everywhere)."""
    return 4 * abs((n % period) / period - 0.5) - 1


THESIS_VALVE = {  # sha256 of the valve's outputs, computed at 638dc5d (before the spool existed)
    "port-volumes": ({}, "fd2bacbe04f27508db44ed4be2ed1478e1522ae6ad1d5f0df3d47ef4341b3bf0"),
    "algebraic-ports": ({"port_volume_A": 0.0, "port_volume_B": 0.0},
                        "a9c1d5cfb6fef4ff4389d9f831442d7219ebc54cac10e6978561655efd1acdac"),
    "one-algebraic-port": ({"port_volume_B": 0.0}, "fc37bbf573fd9809ffe758faa6d1845d82bff3ba1990f1e8239e0930ce3d4ced"),
}


@pytest.mark.parametrize("extra", [{}, {"spool_dynamics": "static", "spool_stroke": KI * RATED, "null_bias": 0.0,
                                        "hysteresis": 0.0, "spool_natural_frequency": 40.0}], ids=["defaults", "explicit"])
@pytest.mark.parametrize("case", THESIS_VALVE.values(), ids=THESIS_VALVE.keys())
def test_the_static_spool_computes_the_valve_of_before_bit_for_bit(case, extra):
    """3000 steps of currents through +-27 mA (past the rated 20 mA, through null) and waves of
    0.5 to 2.5 MPa: the outputs (p, q of both ports, x_v) hash to what the valve gave before the
    spool was an object (638dc5d), with the spool's defaults and with them written out."""
    params, digest = case
    valve = Servovalve(ServovalveParameters(**params, **extra))
    valve.i, valve.c_A, valve.c_B = 0.0, 1.5e6, 1.5e6
    valve.start(0.0)
    rows = []
    for n in range(3000):
        valve.i = 25e-3 * triangle(n, 700) + 2e-3 * triangle(n, 23)
        valve.c_A = 1.5e6 + 1e6 * triangle(n, 90)
        valve.c_B = 1.5e6 + 1e6 * triangle(n + 31, 90)
        valve.step(n * H, H)
        rows.append((valve.p_A, valve.p_B, valve.q_A, valve.q_B, valve.x_v))
    assert hashlib.sha256(np.array(rows).tobytes()).hexdigest() == digest


@pytest.mark.parametrize("dynamics", ["first_order", "second_order"])
def test_a_moving_spool_settles_to_the_static_valve_and_is_symmetric(dynamics):
    """Held at 10 mA, a dynamic spool's valve settles to the static valve's flows (1e-9); -i with
    the loads swapped mirrors +i step by step (1e-12), the ports switching supply and tank where
    x_v crosses 0 within a step."""
    def run(current, c_a, c_b, **params):
        valve = Servovalve(ServovalveParameters(**params))
        valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = 0.0, c_a, c_b, 1e10, 1e10
        valve.start(0.0)
        flows = []
        for n in range(3000):
            valve.i = current * (1.0 if n < 2000 else -1.0)  # through null at step 2000
            valve.step(n * H, H)
            flows.append((valve.q_A, valve.q_B))
        return np.array(flows)

    static = run(10e-3, 1e6, 1e6)
    moving = run(10e-3, 1e6, 1e6, spool_dynamics=dynamics)
    np.testing.assert_allclose(moving[1999], static[1999], rtol=1e-9)
    np.testing.assert_allclose(moving[-1], static[-1], rtol=1e-9)
    plus = run(7e-3, 2.0e6, 0.5e6, spool_dynamics=dynamics)
    minus = run(-7e-3, 0.5e6, 2.0e6, spool_dynamics=dynamics)
    np.testing.assert_allclose(minus[:, ::-1], plus, rtol=1e-12, atol=1e-12 * np.abs(plus).max())


def test_the_linear_models_carry_the_spool_transfer_function():
    """network_response and the lumped-mass model's velocity are the static valve's times S(jw)
    (1e-12); the static valve's are unchanged (no spool term)."""
    from models.line import LineParameters

    line, cylinder = LineParameters(), CylinderParameters()
    f = np.linspace(1.0, 400.0, 50)
    spool = ServovalveParameters(**SPOOLS["second-order-100Hz-0.3"])
    num, den = spool_transfer(spool)
    _, s_jw = signal.freqs(num, den, 2 * np.pi * f)
    static = network_response(ServovalveParameters(), line, line, cylinder, 5e-3, f)
    np.testing.assert_allclose(network_response(spool, line, line, cylinder, 5e-3, f), static * s_jw, rtol=1e-12)
    plain = lumped_mass_model(ServovalveParameters(), line, line, cylinder, 5e-3)
    assert plain.spool is None
    _, g0 = plain.velocity().freqresp(2 * np.pi * f)
    _, g1 = lumped_mass_model(spool, line, line, cylinder, 5e-3).velocity().freqresp(2 * np.pi * f)
    np.testing.assert_allclose(g1, g0 * s_jw, rtol=1e-9)


@pytest.mark.parametrize("params, message", [
    ({"spool_dynamics": "second_order", "spool_natural_frequency": 0.0}, "spool_natural_frequency = 0 Hz: must be > 0"),
    ({"spool_dynamics": "third_order"},
     "spool_dynamics = 'third_order': must be one of 'static', 'first_order', 'second_order'"),
    ({"spool_time_constant": -1e-3}, "spool_time_constant = -0.001 s: must be > 0"),
    ({"spool_damping": 0.0}, "spool_damping = 0: must be > 0"),
    ({"spool_stroke": 1e-4}, "spool_stroke = 0.0001 m: must be at least spool_gain * rated_current = 0.0006096 m"),
    ({"null_bias": 0.02}, "null_bias = 0.02 A: must lie within +-rated_current = +-0.02 A"),
    ({"hysteresis": 0.03}, "hysteresis = 0.03 A: must not exceed rated_current = 0.02 A"),
])
def test_bad_spool_parameters_are_named(params, message):
    with pytest.raises(ParameterError) as info:
        Servovalve(ServovalveParameters(**params))
    assert message in str(info.value)


def test_an_unknown_spool_dynamics_is_refused_before_a_run(tmp_path, capsys, fmu_dir):
    """Through the command line: exit 2, the parameter, its value and the choices, nothing written."""
    out = tmp_path / "run"
    assert cli.main(["run", str(SCENARIOS / "pulse_test.yaml"), "--set", "valve.spool_dynamics=third_order",
                     "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "spool_dynamics" in err and "third_order" in err and "'second_order'" in err
    assert not out.exists()


def test_the_spool_sweep_file(fmu_dir):
    """sweep_spool.yaml: three spool bandwidths with the second-order spool set for every point, and
    the static spool as the reference; every run's system resolves (names and units checked as the
    sweep does before running). At the pulse's peak, 10 mA, the linear network's resonance falls
    with the spool's bandwidth, below the static spool's (measured: 104.7, 107.3 and 107.7 Hz for
    100 Hz, 200 Hz and static; at 50 Hz no peak is 3 dB prominent). (The sweep's own machinery,
    set:, reference: and the figures, runs in tests/test_sweep.py.)"""
    from orchestrator.analyses.grid_sweep import check, load_sweep_file
    from orchestrator.analyses.sweep_point import _linear_figures

    sweep = load_sweep_file(SCENARIOS / "sweep_spool.yaml")
    assert [a.parameters for a in sweep.axes] == [("valve.spool_natural_frequency",)]
    assert sweep.points()[0] == ["valve.spool_dynamics=second_order", "valve.spool_damping=0.7",
                                 "valve.spool_natural_frequency=50 Hz"]
    assert sweep.texts(sweep.reference_changes())[-1] == "valve.spool_dynamics=static"
    systems, units = check(sweep, fmu_dir, say=lambda m: None)
    assert units["valve.spool_natural_frequency"] == "Hz" and units["valve.i"] == "A"
    valves = [s.instances["valve"].parameters for s in systems]
    assert [(v["spool_dynamics"], v["spool_natural_frequency"]) for v in valves[:3]] == [
        ("second_order", 50.0), ("second_order", 100.0), ("second_order", 200.0)]
    assert valves[3]["spool_dynamics"] == "static" and all(v["spool_damping"] == 0.7 for v in valves)
    figures = [_linear_figures(system, 10e-3, "cylinder.v", {"frequency_hz": []}) for system in systems]
    assert "network_peak_frequency_hz" not in figures[0]
    peaks = [f["network_peak_frequency_hz"] for f in figures[1:]]
    assert peaks[0] < peaks[1] < peaks[2] < figures[3]["linear_natural_frequency_hz"]
