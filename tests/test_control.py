"""The closed-loop analyses' numerics (orchestrator.analyses.control_design) against analytic cases: response
metrics, Ziegler-Nichols' reaction curve and Table I, and the sliding plane's existence
conditions (eq 89-90) against the sign of sigma * dsigma/dt computed from the state equations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.analyses import control_design as control, response


def test_metrics_of_a_first_order_step():
    # y = 1 - exp(-t/tau) against a unit step at t = 0: analytic delay, rise and settling times,
    # ISE = tau/2, no overshoot. Sampling at tau/2000: the first sample at or after the threshold,
    # so within one sample (5e-4 tau) of the analytic times.
    tau = 0.02
    t = np.linspace(0, 20 * tau, 40001)
    y = 1 - np.exp(-t / tau)
    r = np.ones_like(t)
    u = np.zeros_like(t)
    m = response.metrics(t, r, y, u)
    dt = t[1]
    assert m["delay"] == pytest.approx(tau * math.log(1 / 0.98), abs=dt)
    assert m["rise_time"] == pytest.approx(tau * math.log(9), abs=dt)
    assert m["settling_time"] == pytest.approx(tau * math.log(50), abs=dt)
    assert m["overshoot"] == 0.0
    assert m["ise"] == pytest.approx(tau / 2, rel=1e-6)
    assert abs(m["steady_error"]) < 1e-7 and m["chattering"] == 0.0


def test_metrics_of_an_underdamped_step_and_a_late_reference():
    # second order, zeta = 0.2, omega = 100 rad/s, step at t = 0.05 s: overshoot
    # exp(-pi zeta / sqrt(1 - zeta^2)), times measured from the step.
    zeta, w, t0 = 0.2, 100.0, 0.05
    t = np.linspace(0, 0.5, 100001)
    tau = np.clip(t - t0, 0, None)
    wd = w * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * w * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))
    r = np.where(t >= t0, 1.0, 0.0)
    m = response.metrics(t, r, y)
    assert m["overshoot"] == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert 0 < m["delay"] < 0.01 and m["rise_time"] < 0.02
    # the 2 % envelope exp(-zeta w t) / sqrt(1 - zeta^2) = 0.02 bounds the settling time
    bound = math.log(1 / (0.02 * math.sqrt(1 - zeta**2))) / (zeta * w)
    assert 0.7 * bound < m["settling_time"] <= bound + 1e-4


def test_metrics_report_an_unsettled_oscillation_and_chattering():
    t = np.linspace(0, 1, 10001)
    y = 1 + 0.1 * np.cos(2 * np.pi * 50 * t)
    y[0] = 0.0
    u = np.sign(np.sin(2 * np.pi * 200 * t))  # a relay switching 400 times a second between -1 and 1
    m = response.metrics(t, np.ones_like(t), y, u)
    assert m["settling_time"] is None
    assert m["steady_ripple"] == pytest.approx(20.0, rel=1e-3)
    assert m["chattering"] == pytest.approx(800.0, rel=0.02)  # 400 jumps of 2 per second


def test_metrics_refuse_a_reference_equal_to_the_start():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="does not differ"):
        response.metrics(t, np.zeros_like(t), np.zeros_like(t))


@pytest.mark.parametrize("K,tau,L", [(2.0, 0.05, 0.01), (4.2, 3e-3, 1.2e-3), (0.5, 1.0, 0.3)])
def test_ziegler_nichols_recovers_a_first_order_plus_delay(K, tau, L):
    # y = K u (1 - exp(-(t - L)/tau)) after the delay: steepest slope K/tau per unit step, its
    # tangent meets 0 at t = L. Required: within 2 %; sampled at tau/500.
    u = 5e-3
    t = np.arange(0, L + 8 * tau, tau / 500)
    y = np.where(t > L, K * u * (1 - np.exp(-(t - L) / tau)), 0.0)
    curve = control.reaction_curve(t, y, u)
    assert curve.slope == pytest.approx(K / tau, rel=0.02)
    assert curve.delay == pytest.approx(L, rel=0.02)
    gains = control.ziegler_nichols(curve)
    R, Ld = curve.slope, curve.delay  # Table I, exactly
    assert gains["P"] == {"Kp": 1 / (R * Ld), "Ki": 0.0, "Kd": 0.0}
    assert gains["PI"] == {"Kp": 0.9 / (R * Ld), "Ki": 0.3 / (R * Ld**2), "Kd": 0.0}
    assert gains["PID"] == {"Kp": 1.2 / (R * Ld), "Ki": 0.6 / (R * Ld**2), "Kd": 0.6 / R}


def test_reaction_curve_of_a_step_later_and_of_a_wrong_sign():
    t = np.linspace(0, 1, 10001)
    y = np.where(t > 0.3, 1 - np.exp(-(t - 0.3) / 0.1), 0.0)
    curve = control.reaction_curve(t, y, 1.0, t_step=0.2)
    assert curve.delay == pytest.approx(0.1, rel=0.02)
    with pytest.raises(ValueError, match="direction"):
        control.reaction_curve(t, -y, 1.0)


def _sigma_dot_signs(c, alpha, beta, b, a, samples=4000, seed=3):
    """sigma * dsigma/dt at random points near the plane sigma = 0 (on both sides), from the
    error equations x_i' = x_{i+1}, x_n' = -sum a_i x_i - b u with u = sum psi_i x_i."""
    rng = np.random.default_rng(seed)
    n = len(a)
    cs = list(c) + [1.0]
    worst = -math.inf
    for _ in range(samples):
        x = rng.normal(size=n)
        x[-1] = -sum(cs[i] * x[i] for i in range(n - 1))  # on the plane
        for side in (1e-7, -1e-7):
            xs = x.copy()
            xs[-1] += side
            sigma = sum(cs[i] * xs[i] for i in range(n))
            u = sum((alpha[i] if xs[i] * sigma > 0 else beta[i]) * xs[i] for i in range(len(alpha)))
            xdot = list(xs[1:]) + [-sum(a[i] * xs[i] for i in range(n)) - b * u]
            sigma_dot = sum(cs[i] * xdot[i] for i in range(n))
            worst = max(worst, sigma * sigma_dot / abs(sigma))
    return worst


@pytest.mark.parametrize("case", ["holds", "alpha1 too small", "beta1 too large", "order 3 holds",
                                  "order 3 with eq 90"])
def test_sliding_conditions_agree_with_the_state_equations(case):
    # When eq 89-90 hold, sigma dsigma/dt < 0 on both sides of the plane at every sampled point;
    # when one fails, some point has sigma dsigma/dt > 0.
    b = 2.0
    if case.startswith("order 3"):
        a = [0.0, 400.0, 35.0]  # a velocity plant integrated: b / (s (s^2 + 35 s + 400))
        c = [300.0, 40.0]
        if case == "order 3 holds":  # gamma1 = -c1 (c2 - a3) = -1500, gamma2 = c1 - a2 - c2 (c2 - a3) = -300
            alpha, beta = [400.0, 30.0], [-1000.0, -200.0]
        else:  # no gain on x2: gamma2 = 0 needs c1 = 400 + 40 * 5 = 600; then gamma1 = -3000
            c = [600.0, 40.0]
            alpha, beta = [400.0], [-2000.0]
    else:
        a = [625.0, 90.0]  # eq 128's rig model, b / (s^2 + 90 s + 625)
        c = [20.0]
        gamma1 = -a[0] - c[0] * (c[0] - a[1])  # 775
        alpha, beta = [gamma1 / b + 100.0], [gamma1 / b - 100.0]
        if case == "alpha1 too small":
            alpha = [gamma1 / b - 50.0]
        elif case == "beta1 too large":
            beta = [gamma1 / b + 50.0]
    conditions = control.sliding_conditions(c, alpha, beta, b, a)
    holds = all(x.holds for x in conditions)
    worst = _sigma_dot_signs(c, alpha, beta, b, a)
    assert holds == case.endswith("holds") or case == "order 3 with eq 90"
    if holds:
        assert worst < 0
    else:
        assert worst > 0
        assert [x.text for x in conditions if not x.holds] == [
            "b alpha1 > gamma1" if case == "alpha1 too small" else "b beta1 < gamma1"]


def test_eq_90_failure_is_named():
    conditions = control.sliding_conditions([300.0, 40.0], [400.0], [-1000.0], 2.0, [0.0, 400.0, 35.0])
    failed = [x for x in conditions if not x.holds]
    assert len(failed) == 1 and failed[0].equation == "eq 90" and failed[0].value == pytest.approx(-300.0)


def test_plant_coefficients_and_a_switched_x_n():
    b, a = control.plant_coefficients([27.0], [1.0, 90.0, 625.0], 2)
    assert b == 27.0 and a == [625.0, 90.0]
    b, a = control.plant_coefficients([54.0], [2.0, 180.0, 1250.0, 0.0], 3)
    assert b == 27.0 and a == [0.0, 625.0, 90.0]
    with pytest.raises(ValueError, match="degree 2"):
        control.plant_coefficients([27.0], [1.0, 90.0, 625.0], 3)
    # the thesis's velocity law switches a gain on x2 = x_n: outside eq 88, said so
    conditions = control.sliding_conditions([10.0], [30.0, 0.005], [-30.0, -0.001], 27.0, [625.0, 90.0])
    assert not conditions[0].holds and conditions[0].equation == "eq 88"
