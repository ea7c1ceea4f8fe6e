"""Signal waveforms, the shared numerics and the parameter machinery."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import ParameterError, SignalSource, SignalSourceParameters, StepError
from models.numerics import locate_crossing, rk4_step, substeps
from models.parameters import Problem


def appendix_h_current(time, scur=10.0):
    """The thesis's pulse, Appendix H, verbatim (mA, s)."""
    if time < 0.002:
        return scur * time / 0.002
    if time < 0.004:
        return scur
    if time < 0.006:
        return 3 * scur * (1 - time / 0.006)
    return 0.0


def test_trapezoid_is_the_appendix_h_pulse():
    p = SignalSourceParameters(kind="trapezoid", amplitude=10e-3)
    for t in np.linspace(0, 0.01, 1001):
        assert p.value(t) == pytest.approx(appendix_h_current(t) * 1e-3, abs=1e-15)


def test_trapezoid_timing_and_amplitude_are_parameters():
    p = SignalSourceParameters(kind="trapezoid", amplitude=2.0, offset=1.0, start_time=0.1, rise_time=0.01,
                               hold_time=0.02, fall_time=0.04)
    assert [p.value(t) for t in (0.0, 0.105, 0.115, 0.15, 0.2)] == pytest.approx([1.0, 2.0, 3.0, 2.0, 1.0])


@pytest.mark.parametrize("kind, times, values", [
    ("constant", [-1.0, 0.0, 5.0], [3.0, 3.0, 3.0]),
    ("step", [0.49, 0.5, 2.0], [1.0, 3.0, 3.0]),
    ("ramp", [0.4, 0.5, 0.501, 0.502, 0.9], [1.0, 1.0, 2.0, 3.0, 3.0]),
    ("sine", [0.4, 0.5, 0.5125, 0.525], [1.0, 1.0, 3.0, 1.0]),
])
def test_waveforms(kind, times, values):
    p = SignalSourceParameters(kind=kind, amplitude=2.0, offset=1.0, start_time=0.5, rise_time=0.002, frequency=20.0)
    assert [p.value(t) for t in times] == pytest.approx(values, abs=1e-12)


def test_signal_source_steps_to_the_end_of_the_interval():
    source = SignalSource(SignalSourceParameters(kind="ramp", amplitude=1.0, rise_time=1.0))
    source.start(0.0)
    assert source.y == 0.0
    source.step(0.0, 0.25)
    assert source.y == 0.25


def test_unknown_waveform_is_named_with_the_choices():
    with pytest.raises(ParameterError, match=r"kind = 'square': must be one of 'constant', 'step', 'ramp', "
                                             r"'sine', 'trapezoid'"):
        SignalSource(SignalSourceParameters(kind="square"))


def test_rk4_is_fourth_order():
    """Global error on dy/dt = -y over [0, 1] falls by 2^4 = 16 when the step halves (within 5 %)."""
    def error(n):
        y = [1.0]
        for _ in range(n):
            y = rk4_step(lambda s, v: [-v[0]], 0.0, y, 1.0 / n)
        return abs(y[0] - math.exp(-1.0))
    assert error(10) / error(20) == pytest.approx(16.0, rel=0.05)


def test_locate_crossing_finds_the_root_within_the_tolerance():
    s = locate_crossing(lambda x: math.cos(x), 0.0, 3.0, 1.0, math.cos(3.0), 1e-12)
    assert abs(s - math.pi / 2) < 1e-11
    assert math.cos(s) <= 0.0  # the event has happened at the returned point
    # a bracket that starts exactly at zero is not taken as the event
    s = locate_crossing(lambda x: x * (1 - x), 0.0, 2.0, 0.0, -2.0, 1e-12)
    assert s == pytest.approx(1.0, abs=1e-11)


def test_substeps_follow_the_stiffness():
    assert substeps(1e-4, 0.0) == 1
    assert substeps(1e-4, 5e3) == 1
    assert substeps(1e-4, 1e4) == 2
    assert substeps(1e-4, 5e6) == 1000


def test_a_step_that_needs_more_substeps_than_rk4_may_take_is_refused():
    # Fewer substeps than the stiffness needs would make RK4 unstable: garbage, not a result.
    with pytest.raises(StepError, match=r"too fast for the step: the fastest rate 1e\+12 1/s needs 2e\+08 RK4 "
                                        r"substeps of the step 0\.0001 s \(at most 1000\)"):
        substeps(1e-4, 1e12)


def test_problem_text_names_value_and_unit():
    assert str(Problem("length", -1.0, "m", "must be > 0")) == "length = -1 m: must be > 0"
    assert str(Problem("kind", "x", "", "must be one of 'a'")) == "kind = 'x': must be one of 'a'"
