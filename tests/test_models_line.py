"""The MOC line and the lumped volume against analytic results, without any FMU.

The line is coupled to boundary models by hand here (the same four equalities the master
makes: p, q from the Q-type side to the line, c, Zc back), so these tests need only ``models``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import (FlowSource, FlowSourceParameters, Line, LineParameters, ParameterError, PressureSource,
                    PressureSourceParameters, StepError, Volume, VolumeParameters)

INCH = 0.0254


def couple(c_model, left, right, steps, h):
    """Run ``left`` (Q) -- ``c_model`` (C, ports a, b) -- ``right`` (Q) for ``steps`` steps;
    return the port pressures and flows of both sources at every communication point."""
    c_model.start(0.0)  # the C-type side first: the sources start from its waves, as the master does
    left.c_port, left.Zc_port = c_model.c_a, c_model.Zc_a
    right.c_port, right.Zc_port = c_model.c_b, c_model.Zc_b
    left.start(0.0)
    right.start(0.0)
    rows = []
    for n in range(steps + 1):
        t = n * h
        c_model.p_a, c_model.q_a = left.p_port, left.q_port
        c_model.p_b, c_model.q_b = right.p_port, right.q_port
        left.c_port, left.Zc_port = c_model.c_a, c_model.Zc_a
        right.c_port, right.Zc_port = c_model.c_b, c_model.Zc_b
        rows.append((t, left.p_port, left.q_port, right.p_port, right.q_port))
        if n < steps:
            for m in (c_model, left, right):
                m.step(t, h)
    return np.array(rows)


def test_pressure_step_reaches_the_blocked_end_after_L_over_c0_and_doubles():
    """Lossless line, pressure step p0 at end a, blocked end b: the far-end pressure is 0 until
    t = L/c0, then 2 p0 (reflection at the closed end) until 3 L/c0, exactly."""
    params = LineParameters(length=2.54, sections=4, friction="none")
    line = Line(params)
    p0 = 1e6
    rows = couple(line, PressureSource(PressureSourceParameters(pressure=p0)),
                  FlowSource(FlowSourceParameters(flow=0.0)), 40, line.h)
    n_arrive = params.sections  # L/c0 = N steps
    far = rows[:, 3]
    assert np.all(far[:n_arrive] == 0.0)
    np.testing.assert_allclose(far[n_arrive:3 * n_arrive], 2 * p0, rtol=1e-12)
    np.testing.assert_allclose(far[3 * n_arrive:5 * n_arrive], 0.0, atol=1e-6 * p0)
    assert rows[n_arrive, 0] == pytest.approx(params.wave_travel_time, rel=1e-12)


@pytest.mark.parametrize("sections", [1, 2, 7])
def test_arrival_time_is_L_over_c0_for_any_section_count(sections):
    """The delay does not depend on the discretisation (the thesis's grid-speed artifact is gone)."""
    params = LineParameters(length=2.54, sections=sections, friction="steady")
    line = Line(params)
    rows = couple(line, PressureSource(PressureSourceParameters(pressure=1e6)),
                  FlowSource(FlowSourceParameters(flow=0.0)), 3 * sections, line.h)
    first = int(np.argmax(rows[:, 3] > 1e3))
    assert abs(rows[first, 0] - params.wave_travel_time) <= line.h * (1 + 1e-9)


def test_flow_step_gives_the_joukowsky_pressure_and_doubles_at_the_blocked_end():
    """Flow Q into end a: p_a jumps to Zc Q (Joukowsky, dp = rho c0 v); with steady friction the
    first-step value is B Q, B = Zc + R dx/2, and the wave doubles at the blocked end after L/c0
    (attenuated by the friction, exp(-R L / (2 Zc)), 0.2 % here; tolerance 0.1 % of that)."""
    params = LineParameters(length=10 * INCH, sections=4, friction="steady")
    line = Line(params)
    q = 50 * params.area  # the thesis's line study: inlet flow 50 x the line area (Appendix B)
    rows = couple(line, FlowSource(FlowSourceParameters(flow=q)), FlowSource(FlowSourceParameters(flow=0.0)),
                  12, line.h)
    zc = params.impedance
    assert rows[1, 1] == pytest.approx(line.B * q, rel=1e-12)
    assert rows[1, 1] == pytest.approx(zc * q, rel=5e-3)
    attenuation = math.exp(-params.resistance * params.length / (2 * zc))
    assert rows[4, 3] == pytest.approx(2 * zc * q * attenuation, rel=1e-3)
    assert rows[3, 3] == 0.0


def test_steady_laminar_friction_gives_the_hagen_poiseuille_drop():
    """Constant flow through the line into a zero-pressure reservoir settles at p_a = R L Q
    (R = 128 mu / (pi D^4)); after 2 s the water hammer has decayed to 1e-8 (tolerance 0.1 %)."""
    params = LineParameters(length=100 * INCH, sections=4)
    line = Line(params)
    q = 1e-5
    rows = couple(line, FlowSource(FlowSourceParameters(flow=q)), PressureSource(PressureSourceParameters(pressure=0)),
                  int(2.0 / line.h), line.h)
    assert rows[-1, 1] == pytest.approx(params.resistance * params.length * q, rel=1e-3)
    assert rows[-1, 4] == pytest.approx(q, rel=1e-6)  # all of it arrives


def test_running_off_the_natural_step_keeps_the_capacitance_and_reports_the_deviation():
    params = LineParameters(length=1.0, sections=5, time_step=1.1 * LineParameters(length=1.0, sections=5).natural_step)
    assert params.wave_speed_deviation == pytest.approx(1 / 1.1 - 1, rel=1e-12)
    # N segments of delay h and impedance Zc hold N h / Zc = A L / beta of capacitance
    assert params.sections * params.communication_step / params.impedance == pytest.approx(
        params.area * params.length / params.bulk_modulus, rel=1e-12)


def test_a_step_the_line_cannot_take_is_refused_with_the_step_it_needs():
    # Longer than the wave travel time (228 us), it cannot fit itself to it (tests/test_host_step.py
    # for the steps it fits to); a master counting whole nanoseconds is accepted as its own step.
    line = Line(LineParameters())
    line.start(0.0)
    with pytest.raises(StepError, match=r"needs, 5\.70087713e-05 s .*length/\(sections\*c0\)"):
        line.step(0.0, 3e-4)
    line.step(0.0, round(line.h, 9))
    assert line.warnings == []


@pytest.mark.parametrize("changes, names", [
    (dict(length=-1.0), ["length"]),
    (dict(diameter=0.0), ["diameter"]),
    (dict(sections=0), ["sections"]),
    (dict(length=0.0, bulk_modulus=-1.0, friction="turbulent"), ["length", "bulk_modulus", "friction"]),
    (dict(time_step=1e-3), ["time_step"]),
])
def test_non_physical_line_parameters_are_all_named(changes, names):
    with pytest.raises(ParameterError) as info:
        Line(LineParameters(**changes))
    assert [p.name for p in info.value.problems] == names
    for name in names:
        assert f"{name} = " in str(info.value)


def test_volume_pressurises_at_beta_q_over_v():
    """Flow Q into a volume V with the other port blocked: the mean port pressure rises at
    dp/dt = beta Q / V exactly (tolerance 1e-12), and the ports differ only by the element's
    parasitic inertance, +-Zc Q = beta h Q / V (one step's rise)."""
    params = VolumeParameters(volume=1e-5, time_step=1e-5)
    volume = Volume(params)
    q = 1e-6
    rows = couple(volume, FlowSource(FlowSourceParameters(flow=q)), FlowSource(FlowSourceParameters(flow=0.0)),
                  200, params.time_step)
    t, mean = rows[:, 0], 0.5 * (rows[:, 1] + rows[:, 3])
    rise = params.bulk_modulus * q / params.volume
    np.testing.assert_allclose(mean, rise * t + 0.5 * params.impedance * q, rtol=1e-12)
    np.testing.assert_allclose(np.abs(rows[:, 1] - rows[:, 3]), params.impedance * q, rtol=1e-9)


def test_volume_refuses_another_step_once_it_has_advanced():
    volume = Volume(VolumeParameters(time_step=1e-5))
    volume.step(0.0, 1e-5)
    with pytest.raises(StepError, match="time_step"):
        volume.step(1e-5, 2e-5)


@pytest.mark.parametrize("sections, friction", [(4, "none"), (8, "none"), (3, "none"), (8, "unsteady")])
def test_mid_line_pressure_sees_the_step_after_half_the_travel_time(sections, friction):
    """A pressure step p0 at end a of a line blocked at b: ``p_mid`` is 0 until the front reaches
    x = L/2, then p0 (lossless: exactly) until the reflection from the blocked end comes back, at
    3 L/(2 c0), then 2 p0. An odd count has no node at L/2: the mean of the two beside it."""
    params = LineParameters(length=2.54, sections=sections, friction=friction)
    line = Line(params)
    p0 = 1e6
    source, end = PressureSource(PressureSourceParameters(pressure=p0)), FlowSource(FlowSourceParameters(flow=0.0))
    line.start(0.0)
    source.c_port, source.Zc_port, end.c_port, end.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
    source.start(0.0)
    end.start(0.0)
    mid = []
    for n in range(3 * sections):
        line.p_a, line.q_a, line.p_b, line.q_b = source.p_port, source.q_port, end.p_port, end.q_port
        source.c_port, source.Zc_port, end.c_port, end.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
        mid.append(line.p_mid)
        for m in (line, source, end):
            m.step(n * line.h, line.h)
    mid = np.array(mid) / p0
    half = sections // 2
    if friction == "none" and sections % 2 == 0:
        assert np.all(mid[:half] == 0.0)
        np.testing.assert_allclose(mid[half:3 * half], 1.0, rtol=1e-12)
        np.testing.assert_allclose(mid[3 * half:3 * half + 2], 2.0, rtol=1e-12)
    elif friction == "none":  # nodes 1 and 2 of 3: the front reaches node 1 after a step, node 2 after two
        np.testing.assert_allclose(mid[:4], [0.0, 0.5, 1.0, 1.0], atol=1e-12)
    else:  # unsteady friction: the front arrives at the same time, a little lower
        assert np.all(mid[:half] == 0.0) and 0.8 < mid[half] < 1.0


def test_a_line_whose_state_overflows_fails_its_step_naming_the_outputs_and_inputs():
    line = Line(LineParameters(friction="none"))
    line.start(0.0)
    line.u[:] = 1.5e308
    line.w[:] = -1.5e308
    with pytest.raises(StepError, match=r"a\.c = (inf|-inf|nan), b\.c = .* after the step from t = 0 s to "
                                        r"5\.7\d*e-05 s, from finite inputs \(a\.p = 0, a\.q = 0, b\.p = 0, b\.q = 0\): "
                                        r"the state overflowed"):
        line.step(0.0, line.h)
