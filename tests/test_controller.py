"""The controller models (models.controller) on their own: the thesis's PID and VSS laws,
sampling and hold, saturation, offset and seeded noise. Exact comparisons unless stated."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import ParameterError, PIDController, PIDControllerParameters, VSSController, VSSControllerParameters

H = 57.0088e-6  # the master step of the 10-inch system


def drive(model, reference, measurement, h=H, t0=0.0):
    """Step ``model`` with the given input sequences; return its current after each step."""
    model.start(t0)
    out = []
    t = t0
    for r, c in zip(reference, measurement):
        model.reference, model.measurement = r, c
        model.step(t, h)
        t += h
        out.append(model.current)
    return np.array(out)


class FirstOrderLoop:
    """A controller closing a loop around ``dy/dt = (K i - y) / tau`` (exact discretisation)."""

    def __init__(self, model, K=4.2, tau=2e-3):
        self.model, self.K, self.tau = model, K, tau

    def run(self, reference, h=H):
        m, y, t = self.model, 0.0, 0.0
        m.start(0.0)
        ys, us = [], []
        a = math.exp(-h / self.tau)
        for r in reference:
            m.reference, m.measurement = r, y
            m.step(t, h)
            t += h
            y = a * y + (1 - a) * self.K * m.current
            ys.append(y)
            us.append(m.current)
        return np.array(ys), np.array(us)


@pytest.mark.parametrize("on", ["measurement", "error"])
def test_incremental_equals_positional_while_not_saturating(on):
    # Same gains, same closed loop: the two forms of eq 80/85 give the same current (round-off
    # aside: 1e-12 of the peak) as long as neither saturates.
    n = 4000
    reference = np.minimum(np.arange(n) * H / 10e-3, 1.0) * 0.021  # the ramp of pid_velocity.yaml
    runs = {}
    for form in ("incremental", "positional"):
        p = PIDControllerParameters(Kp=0.3, Ki=150.0, Kd=1e-4, form=form, proportional_on=on, saturation=1.0)
        runs[form] = FirstOrderLoop(PIDController(p)).run(reference)
    (y1, u1), (y2, u2) = runs["incremental"], runs["positional"]
    assert np.max(np.abs(u1)) < 1.0  # never saturated
    assert np.max(np.abs(u1 - u2)) <= 1e-12 * np.max(np.abs(u1))
    assert abs(y1[-1] - 0.021) < 1e-3 * 0.021  # and the loop tracks the ramp's end


def test_forms_differ_once_saturated_and_the_incremental_does_not_wind_up():
    reference = np.full(3000, 0.021)
    runs = {}
    for form in ("incremental", "positional"):
        p = PIDControllerParameters(Kp=0.0, Ki=2000.0, form=form, saturation=2e-3)
        runs[form] = FirstOrderLoop(PIDController(p)).run(reference)
    for y, u in runs.values():
        assert np.max(np.abs(u)) == pytest.approx(2e-3, rel=0, abs=0)  # clamped exactly
    assert np.max(np.abs(runs["incremental"][1] - runs["positional"][1])) == 0  # both held at the limit
    # with a reachable reference both recover at once after saturation: no wind-up
    reference = np.concatenate([np.full(1500, 0.021), np.full(3000, 0.002)])
    for form in ("incremental", "positional"):
        p = PIDControllerParameters(Kp=0.0, Ki=500.0, form=form, saturation=2e-3)
        y, u = FirstOrderLoop(PIDController(p)).run(reference)
        assert abs(y[-1] - 0.002) < 1e-3 * 0.002


def test_thesis_incremental_law_by_hand():
    # eq 85 with ki = Ki T, kd = Kd / T, the output held between samples of T = 4 master steps.
    T = 4 * H
    p = PIDControllerParameters(Kp=2.0, Ki=3.0 / T, Kd=5.0 * T, sample_time=T, saturation=1e9)
    c = [0.0, 0.1, 0.3, 0.2, 0.25]
    r = 1.0
    m, c1, c2, expected = 0.0, 0.0, 0.0, []
    for cn in c:
        m += 2.0 * (c1 - cn) + 3.0 * (r - cn) + 5.0 * (2 * c1 - c2 - cn)
        c2, c1 = c1, cn
        expected += [m] * 4
    measurement = np.repeat(c, 4)
    got = drive(PIDController(p), np.full(len(measurement), r), measurement)
    assert got == pytest.approx(expected, rel=1e-12)


def test_sample_and_hold():
    # T = 1 ms with 57 us steps: the output changes only at the steps holding a sample instant,
    # one change per millisecond, from the input held at the step's start.
    p = PIDControllerParameters(Ki=0.1, sample_time=1e-3)  # 0.1 mA per sample: far from saturating
    n = int(0.05 / H)
    u = drive(PIDController(p), np.ones(n), np.zeros(n))
    changes = np.nonzero(np.diff(np.concatenate([[0.0], u])))[0]
    assert len(changes) == 50
    t_start = changes * H  # start of the step that took each sample
    k = np.arange(50) * 1e-3
    assert np.all((t_start <= k + 1e-12) & (k < t_start + H))
    assert u[-1] == pytest.approx(50 * 0.1 * 1e-3, rel=1e-12)  # ki = Ki T per sample


def test_saturation_then_offset():
    p = PIDControllerParameters(Ki=1e6, saturation=10e-3, offset=2.4e-3)
    u = drive(PIDController(p), np.ones(20), np.zeros(20))
    assert u[-1] == pytest.approx(12.4e-3, rel=1e-15)
    u = drive(PIDController(p), -np.ones(20), np.zeros(20))
    assert u[-1] == pytest.approx(-7.6e-3, rel=1e-15)
    m = PIDController(p)
    m.start(0.0)
    assert m.current == 2.4e-3  # before the first step: the offset


def test_noise_is_seeded_and_has_the_given_spread():
    def run(seed):
        p = PIDControllerParameters(Kp=1.0, proportional_on="error", noise_std=1e-3, noise_seed=seed)
        m = PIDController(p)
        drive(m, np.zeros(1), np.zeros(1))
        errors = []
        for _ in range(20000):
            m.step(0.0 + len(errors) * 1e-4, 1e-4)
            errors.append(m.error)
        return np.array(errors)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.std(a) == pytest.approx(1e-3, rel=0.03)  # 20 000 samples: 1 % standard error
    assert abs(np.mean(a)) < 3e-3 / math.sqrt(len(a)) * 3


def test_vss_law_is_the_thesis_switching_law():
    # eq 88 as the thesis's programs write it (Appendix R): psi_i = alpha_i if x_i sigma > 0 else beta_i.
    rng = np.random.default_rng(7)
    T = 1e-4
    p = VSSControllerParameters(sample_time=T, order=2, c1=10.0, alpha1=1.2, beta1=-0.9, alpha2=0.02, beta2=-0.004,
                                saturation=1e9)
    m = VSSController(p)
    c = rng.normal(0, 0.01, 200)
    u = drive(m, np.zeros(len(c)), c, h=T)
    x1_prev = None
    for n, cn in enumerate(c):
        x1 = -cn
        x2 = 0.0 if x1_prev is None else (x1 - x1_prev) / T
        x1_prev = x1
        sigma = 10.0 * x1 + x2
        psi1 = 1.2 if x1 * sigma > 0 else -0.9
        psi2 = 0.02 if x2 * sigma > 0 else -0.004
        assert u[n] == pytest.approx(psi1 * x1 + psi2 * x2, rel=1e-12, abs=1e-15)


def test_vss_order_3_states_and_delta0():
    T = 1e-4
    p = VSSControllerParameters(sample_time=T, order=3, c1=400.0, c2=40.0, alpha1=1.0, beta1=-1.0, delta0=1e-3,
                                saturation=1e9)
    m = VSSController(p)
    c = np.array([0.0, 1e-4, 3e-4, 6e-4])
    u = drive(m, np.zeros(4), c, h=T)
    x1 = -c
    x2 = np.concatenate([[0.0], np.diff(x1) / T])
    x3 = np.concatenate([[0.0], np.diff(x2) / T])
    x3[1] = (x2[1] - 0.0) / T
    sigma = 400 * x1 + 40 * x2 + x3
    expected = np.where(x1 * sigma > 0, 1.0, -1.0) * x1 + 1e-3 * np.sign(sigma)
    assert u == pytest.approx(expected, rel=1e-12)
    assert m.x3 == pytest.approx(x3[-1]) and m.sigma == pytest.approx(sigma[-1] / 400)


def test_boundary_layer_makes_the_law_continuous():
    # Across sigma = 0 the pure law jumps by (alpha - beta)|x1|; with a layer Phi it is continuous
    # and equals the pure law outside the layer.
    T = 1e-4
    kw = dict(sample_time=T, order=2, c1=10.0, alpha1=2.0, beta1=-2.0, saturation=1e9)

    def u_at(x1, x2, phi):
        m = VSSController(VSSControllerParameters(boundary_layer=phi, **kw))
        m.start(0.0)
        m.reference, m.measurement = 0.0, -(x1 - x2 * T)  # first sample: x1 - x2 T
        m.step(0.0, T)
        m.measurement = -x1
        m.step(T, T)
        return m.current

    x1 = 0.01
    for x2 in (-0.1 + 1e-6, -0.1 - 1e-6):  # sigma = 10 x1 + x2 just above and just below 0
        assert abs(u_at(x1, x2, 1e-3)) < 1e-4  # continuous through 0
    assert abs(u_at(x1, -0.1 + 1e-6, 0.0) - u_at(x1, -0.1 - 1e-6, 0.0)) == pytest.approx(4.0 * x1, rel=1e-6)
    assert u_at(x1, 0.5, 1e-3) == pytest.approx(u_at(x1, 0.5, 0.0), rel=1e-12)  # sigma/c1 = 0.06 >> Phi


def test_bad_parameters_are_listed():
    with pytest.raises(ParameterError) as e:
        PIDControllerParameters(sample_time=0.0, saturation=-1.0, form="velocity", noise_seed=-1).check()
    text = str(e.value)
    for name in ("sample_time", "saturation", "form", "noise_seed"):
        assert name in text
    with pytest.raises(ParameterError, match="c2"):
        VSSControllerParameters(order=3, c2=0.0).check()
    with pytest.raises(ParameterError, match="order"):
        VSSControllerParameters(order=4).check()
