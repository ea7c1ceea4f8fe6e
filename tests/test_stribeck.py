"""Stribeck friction of the cylinder (models/cylinder/friction.py) against its analytic curve, in-process.

The cylinder is driven through its port inputs as in test_models_valve_cylinder.py: a port that
sees a wave ``c`` through an impedance ``Zc`` takes the flow ``q = (c - p)/Zc``. The Stribeck
curve (Armstrong-Helouvry, Dupont and Canudas de Wit 1994, Automatica 30(7)) is

    F(v) = sign(v) [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] + b v.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from conftest import SCENARIOS
from models import Cylinder, CylinderParameters, ParameterError
from models.constants import LINE_IMPEDANCE
from models.cylinder.piston import EVENT_TOLERANCE
from models.interface import StepError
from models.cylinder.friction import CoulombStiction, StribeckFriction, piston_friction, steepest_stribeck_slope
from orchestrator.core import runner

H = 5.7e-5
"""[s] the seed system's communication step."""
V_S = 5e-3
"""[m/s] a Stribeck velocity of a few mm/s, as fitted to hydraulic cylinder seals."""
P0 = 2e6
"""[Pa] the chambers' mean pressure."""


def stribeck_curve(p: CylinderParameters, v: float) -> float:
    """[N] the friction magnitude the piston's sliding at ``v`` [m/s] must overcome (the curve above)."""
    fc = p.coulomb_force
    drop = (p.breakaway_force - fc) * math.exp(-(abs(v) / p.stribeck_velocity) ** p.stribeck_exponent)
    return math.copysign(fc + drop, v) + p.viscous_friction * v


def stribeck(**changes) -> CylinderParameters:
    """The seed cylinder (Table II, 2 in^3 chambers) with F_s = 2 F_c, v_s = 5 mm/s, delta = 2."""
    values = dict(stiction_ratio=2.0, stribeck_velocity=V_S, initial_pressure_A=P0, initial_pressure_B=P0)
    values.update(changes)
    return CylinderParameters(**values)


def driven(p: CylinderParameters, c_a: float, c_b: float, z: float) -> Cylinder:
    cyl = Cylinder(p)
    cyl.c_A, cyl.c_B, cyl.Zc_A, cyl.Zc_B, cyl.F_ext = c_a, c_b, z, z, 0.0
    cyl.start(0.0)
    return cyl


SPEEDS = np.geomspace(0.1, 30.0, 10) * V_S


def test_steady_friction_at_ten_speeds_is_the_stribeck_curve():
    """Each port sees a line of the thesis's impedance Zc whose wave is set so that the piston
    would slide steadily at ``v*`` against the curve (``c_A = p0 + F(v*)/(2 A_p) + Zc A_p v*``,
    ``c_B`` mirrored): the flow ``A_p v*`` in at A and out at B. The ports' impedance damps the
    oil column (a Maxwell element of the chambers' stiffness and ``A_p^2 Zc``), which is what
    keeps steady sliding stable where the Stribeck curve falls (b = 100 N s/m here is below the
    steepest negative slope, 7.6 kN s/m). After 0.1 s, at ten speeds from 0.1 to 30 v_s in
    both directions, the force balance ``A_p (p_A - p_B) + F_ext`` equals the curve at the
    measured speed to 1e-9 (the issue asks 0.5 %; measured: 3e-14), the published
    ``F_friction`` is its opposite, and the speed is ``v*`` to 1e-9."""
    p = stribeck(viscous_friction=100.0)
    a, z = p.area, LINE_IMPEDANCE
    worst = 0.0
    for target in [s * v for v in SPEEDS for s in (1.0, -1.0)]:
        dp = stribeck_curve(p, target) / a
        cyl = driven(p, P0 + dp / 2 + z * a * target, P0 - dp / 2 - z * a * target, z)
        speeds = []
        for n in range(round(0.1 / H)):
            cyl.step(n * H, H)
            speeds.append(cyl.v)
        assert not cyl.stuck
        assert np.ptp(speeds[-200:]) <= 1e-12 * abs(target)           # steady
        balance = a * (cyl.p_A - cyl.p_B) + cyl.F_ext
        error = balance / stribeck_curve(p, cyl.v) - 1
        worst = max(worst, abs(error))
        assert abs(error) <= 1e-9, (target, balance, stribeck_curve(p, cyl.v))
        assert cyl.F_friction == pytest.approx(-balance, rel=1e-12)
        assert cyl.v == pytest.approx(target, rel=1e-9)
    assert worst <= 5e-3                                                 # the figure


@pytest.mark.parametrize("exponent", [1.0, 1.5, 2.0, 3.0, 10.0])
def test_damping_is_the_steepest_slope_of_the_sliding_friction(exponent):
    """``damping = b + (F_s - F_c)/v_s S(delta)`` bounds ``|dF/dv|`` of the sliding friction, and
    without viscous friction it is that steepest slope: the secant slopes of the friction on a
    grid of 2e5 intervals from 0 to 5 v_s stay below it (mean value theorem) and reach it to
    1e-4 (the grid's resolution: 1.3e-5 for delta = 1, whose steepest slope is at v = 0)."""
    law = piston_friction(stribeck(stribeck_exponent=exponent))
    assert isinstance(law, StribeckFriction)
    v = np.linspace(0.0, 5 * V_S, 200_001)
    force = np.array([-law.force(False, 0.0, x, 1.0) for x in v])
    secant = np.abs(np.diff(force) / np.diff(v))
    assert secant.max() <= law.damping
    assert secant.max() >= (1 - 1e-4) * law.damping
    assert law.damping == (law.breakaway_force - law.coulomb_force) / V_S * steepest_stribeck_slope(exponent)
    viscous = piston_friction(stribeck(stribeck_exponent=exponent, viscous_friction=300.0))
    assert viscous.damping == pytest.approx(law.damping + 300.0, rel=1e-15)
    assert steepest_stribeck_slope(2.0) == pytest.approx(math.sqrt(2 / math.e), rel=1e-15)


def test_defaults_keep_coulomb_stiction():
    """``stribeck_velocity = 0`` (the default) keeps today's law object, whatever the exponent."""
    for p in (CylinderParameters(), CylinderParameters(stribeck_exponent=5.0, stiction_ratio=1.5)):
        law = piston_friction(p)
        assert type(law) is CoulombStiction
        assert (law.coulomb_force, law.breakaway_force, law.damping) == (p.coulomb_force, p.breakaway_force,
                                                                          p.viscous_friction)


def history(cyl: Cylinder, steps: int) -> np.ndarray:
    """Every state and output after each step, with chamber A's wave a sine that makes the piston
    break away, slide, reverse, stick and hit its stops (a 0.1 mm stroke)."""
    rows = []
    for n in range(steps):
        cyl.c_A = P0 + 4e5 * math.sin(2 * math.pi * 15.0 * n * H)
        cyl.step(n * H, H)
        rows.append((cyl.x, cyl.v, cyl.p_A, cyl.p_B, cyl.q_A, cyl.q_B, cyl.F_friction, cyl.stuck, cyl.direction))
    return np.array(rows)


def sine_driven(law: CoulombStiction | None = None, **changes) -> Cylinder:
    p = stribeck(stroke=1e-4, viscous_friction=50.0, **changes)
    cyl = driven(p, P0, P0, LINE_IMPEDANCE)
    if law is not None:
        cyl.friction = law
    return cyl


def test_zero_stribeck_terms_give_todays_results_bit_for_bit():
    """With the Stribeck terms zeroed the results are today's to the bit: (1) the default law
    against today's law object set by hand; (2) Stribeck's law with F_s = F_c (its Stribeck
    term zero, v_s > 0) against Coulomb friction, through break-aways, reversals, sticks and
    end stops (0.3 s)."""
    steps = round(0.3 / H)
    today = history(sine_driven(stiction_ratio=1.0, stribeck_velocity=0.0), steps)
    p = stribeck(stroke=1e-4, viscous_friction=50.0, stiction_ratio=1.0)
    by_hand = history(sine_driven(CoulombStiction(p.coulomb_force, p.breakaway_force, p.viscous_friction),
                                  stiction_ratio=1.0, stribeck_velocity=0.0), steps)
    zeroed = sine_driven(stiction_ratio=1.0)
    assert isinstance(zeroed.friction, StribeckFriction)
    zeroed = history(zeroed, steps)
    assert np.array_equal(today, by_hand) and np.array_equal(today, zeroed)
    assert np.any(today[:, 0] == 5e-5) and np.any(today[:, 0] == -5e-5)  # it reached both stops
    assert np.any(today[:, 7] == 1.0) and np.any(today[:, 8] == 1.0) and np.any(today[:, 8] == -1.0)


def test_stribeck_friction_makes_a_piston_pushed_through_its_oil_column_stick_and_slip():
    """Ideal flow sources (Zc = 1e30) push A_p v0 into chamber A and out of B at v0 = 0.1 v_s:
    the oil column is a spring of k = beta A_p^2 (1/V_A + 1/V_B) whose far end moves at v0,
    and without damping the falling Stribeck curve makes the piston stick and slip. While stuck
    the piston is at rest and static friction holds the drive (|drive| <= F_s); the drive then
    rises at dF/dt = k(x) v0 exactly (the chambers' volumes at the resting x), so each stick
    ends at t_n + (F_s - drive_n)/(k v0) after the last stuck step t_n: a copy of the cylinder
    stepped to that time less EVENT_TOLERANCE * H is still stuck, one stepped to it plus
    EVENT_TOLERANCE * H slides (measured: the break-away is within 2e-13 H of the prediction).
    Over each cycle (break-away to break-away, the drive back at F_s) the piston advances v0
    times the cycle's time, to 1e-3 (k changes by 1e-6 over the run). With Coulomb friction
    (F_s = F_c) the same drive gives steady sliding after the first break-away."""
    p = stribeck()
    a, z, v0 = p.area, 1e30, 0.1 * V_S
    fs, tol = p.breakaway_force, EVENT_TOLERANCE * H
    cyl = driven(p, P0 + z * a * v0, P0 - z * a * v0, z)
    rows, breaks = [], []
    for n in range(round(0.1 / H)):
        before = copy.deepcopy(cyl) if cyl.stuck else None
        cyl.step(n * H, H)
        drive = a * (cyl.p_A - cyl.p_B)
        rows.append((cyl.x, cyl.v, cyl.stuck, drive, cyl.F_friction))
        if before is not None and not cyl.stuck:                        # a stick ended within this step
            k = p.bulk_modulus * a * a * (1 / (p.chamber_volume_A + a * before.x)
                                          + 1 / (p.chamber_volume_B - a * before.x))
            t_left = (fs - a * (before.p_A - before.p_B)) / (k * v0)
            assert tol < t_left <= H
            for h, stuck in ((t_left - tol, True), (t_left + tol, False)):
                probe = copy.deepcopy(before)
                probe.step(n * H, h)
                assert probe.stuck is stuck, (n, h, t_left)
            breaks.append((n * H + t_left, before.x))
    x, v, stuck, drive, friction = np.array(rows).T
    stuck = stuck.astype(bool)
    assert len(breaks) >= 10 and 0.05 < stuck.mean() < 0.5             # it sticks and slips, again and again
    assert np.all(v[stuck] == 0.0) and np.all(np.abs(drive[stuck]) <= fs)
    assert np.array_equal(friction[stuck], -drive[stuck])
    starts = np.flatnonzero(stuck[1:] & ~stuck[:-1]) + 1
    ends = np.flatnonzero(stuck[:-1] & ~stuck[1:])
    for s, e in zip(starts, ends[ends >= starts[0]]):
        assert np.all(x[s:e + 1] == x[s])                                # at rest through each stick
    assert v.max() > 1.5 * v0 and np.all(v >= 0.0)                      # slips overshoot, never reverse
    assert np.abs(friction[~stuck]).min() < fs - 0.01 * (fs - p.coulomb_force)
    (t1, x1), (t2, x2) = breaks[1], breaks[-1]
    assert (x2 - x1) / (v0 * (t2 - t1)) == pytest.approx(1.0, rel=1e-3)

    coulomb = driven(stribeck(stiction_ratio=1.0), P0 + z * a * v0, P0 - z * a * v0, z)
    held = []
    for n in range(round(0.1 / H)):
        coulomb.step(n * H, H)
        held.append(coulomb.stuck)
    first = held.index(False)
    assert not any(held[first:])


@pytest.mark.parametrize("name, value, match", [
    ("stribeck_velocity", -1e-3, "stribeck_velocity = -0.001 m/s: must be >= 0"),
    ("stribeck_velocity", math.nan, "stribeck_velocity = nan m/s: must be >= 0"),
    ("stribeck_exponent", 0.5, "stribeck_exponent = 0.5: must be >= 1"),
    ("stribeck_exponent", 12.0, "stribeck_exponent = 12: must be <= 10"),
])
def test_bad_stribeck_parameters_are_refused_by_name(name, value, match):
    with pytest.raises(ParameterError, match=match):
        Cylinder(stribeck(**{name: value}))


def test_a_far_too_small_stribeck_velocity_is_refused_at_the_first_step():
    """v_s = 1 nm/s makes the curve's slope 3.8e10 N s/m, a mechanical rate of 8.4e8 1/s: the step
    says so, naming the Stribeck velocity among the suspects, instead of substepping for ever."""
    cyl = driven(stribeck(stribeck_velocity=1e-9), P0, P0, LINE_IMPEDANCE)
    with pytest.raises(StepError, match="too fast for the step.*a Stribeck velocity"):
        cyl.step(0.0, H)


def test_the_low_speed_scenario_sticks_and_slips_and_coulomb_friction_slides(fmu_dir):
    """scenarios/stribeck_low_speed.yaml through the FMUs (0.3 s): the piston, fed 2.1 mm/s of
    oil by the valve at 0.5 mA, sticks and slips again and again after 0.1 s (more than 15
    break-aways, at rest 5-30 % of the time); at rest static friction holds at most F_s =
    1.5 fc m g; sliding, the friction it publishes is the Stribeck curve at its speed with the
    scenario's parameters (5 mm/s, exponent 2) to 1e-12. With Coulomb friction instead
    (stribeck_velocity = 0, stiction_ratio = 1) the piston breaks away once and slides."""
    p = CylinderParameters(stiction_ratio=1.5, stribeck_velocity=5e-3, stribeck_exponent=2.0)
    path = SCENARIOS / "stribeck_low_speed.yaml"
    _, result = runner.simulate(runner.load(path, fmu_dir=fmu_dir, say=lambda message: None))
    v, friction = result["cylinder.v"], result["cylinder.F_friction"]
    rest, late = v == 0.0, result.time > 0.1
    assert np.sum(rest[:-1] & ~rest[1:] & late[:-1]) > 15 and 0.05 < rest[late].mean() < 0.3
    assert np.all(np.abs(friction[rest]) <= p.breakaway_force * (1 + 1e-12))
    sliding = ~rest
    curve = np.array([stribeck_curve(p, x) for x in v[sliding]])
    assert np.allclose(friction[sliding], -curve, rtol=1e-12, atol=0.0)
    assert np.all(v[late] >= 0.0) and v[late].max() > 2 * v[late].mean()

    coulomb = runner.load(path, ["cylinder.stribeck_velocity=0", "cylinder.stiction_ratio=1"], fmu_dir=fmu_dir,
                          say=lambda message: None)
    _, result = runner.simulate(coulomb)
    rest = result["cylinder.v"] == 0.0
    assert np.sum(rest[:-1] & ~rest[1:]) == 1 and not rest[result.time > 0.05].any()
