"""Servovalve and cylinder models against analytic results, without any FMU.

The Q-type models are driven directly through their port inputs: a port that sees a wave ``c``
through an impedance ``Zc`` is a line held at pressure ``c`` (``Zc`` tiny: a stiff pressure
source; ``Zc`` huge: a blocked port).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import Cylinder, CylinderParameters, ParameterError, Servovalve, ServovalveParameters
from models.constants import PSI
from models.numerics import orifice_flow

H = 5.7e-5


def valve_at(current, c_a, c_b, z=1e10, steps=4000, **params):
    valve = Servovalve(ServovalveParameters(**params))
    valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = current, c_a, c_b, z, z
    valve.start(0.0)
    for n in range(steps):
        valve.step(n * H, H)
    return valve


@pytest.mark.parametrize("volume", [0.0, 8.194e-6])
def test_valve_orifice_flow_matches_cd_w_xv_sqrt(volume):
    """Steady flow P->A and B->T: q = Cd w x_v sqrt(2 dp/rho) at the drop that settles across
    each orifice, to the regularisation's dp_t^2/(4 dp^2) (1e-4 at 0.5 MPa; tolerance 1.1 times
    that), and exactly (1e-9) the regularised orifice law."""
    p = ServovalveParameters()
    valve = valve_at(10e-3, 1.0e6, 1.0e6, port_volume_A=volume, port_volume_B=volume)
    xv = p.spool_gain * 10e-3
    k = p.discharge_coefficient * p.orifice_width * xv * math.sqrt(2 / p.density)
    assert valve.x_v == pytest.approx(xv)
    dp_a, dp_b = p.supply_pressure - valve.p_A, valve.p_B - p.tank_pressure
    # the flow arriving from line A is negative: the valve pushes oil out of port A
    assert -valve.q_A == pytest.approx(orifice_flow(k, dp_a, p.transition_pressure), rel=1e-9)
    assert valve.q_B == pytest.approx(orifice_flow(k, dp_b, p.transition_pressure), rel=1e-9)
    for q, dp in ((-valve.q_A, dp_a), (valve.q_B, dp_b)):
        assert dp > 5e5
        assert q == pytest.approx(k * math.sqrt(dp), rel=1.1 * p.transition_pressure**2 / (4 * dp**2))
    # and the port pressure obeys the TLM relation p = c - Zc q
    assert valve.p_A == pytest.approx(1.0e6 - 1e10 * valve.q_A, rel=1e-9)


def test_valve_is_symmetric_in_the_sign_of_the_current():
    """-i with the loads swapped gives the mirrored flows (the thesis's negative branch was not a valve)."""
    plus = valve_at(+7e-3, 2.0e6, 0.5e6)
    minus = valve_at(-7e-3, 0.5e6, 2.0e6)
    assert minus.q_A == pytest.approx(plus.q_B, rel=1e-12)
    assert minus.q_B == pytest.approx(plus.q_A, rel=1e-12)
    assert minus.x_v == pytest.approx(-plus.x_v)


def test_valve_spool_saturates_at_the_rated_current():
    rated = valve_at(20e-3, 1e6, 1e6)
    beyond = valve_at(35e-3, 1e6, 1e6)
    assert beyond.x_v == rated.x_v
    assert beyond.q_A == rated.q_A


def test_valve_closed_passes_no_flow():
    valve = valve_at(0.0, 1e6, 2e6, steps=200, initial_pressure_A=1e6, initial_pressure_B=2e6)
    assert valve.q_A == 0.0 and valve.q_B == 0.0


def test_orifice_regularisation_is_sqrt_away_from_zero_and_linear_at_it():
    k, dp_t = 1e-8, 1e4
    for dp in (1e6, 3e5, -2e6):
        exact = k * math.copysign(math.sqrt(abs(dp)), dp)
        assert orifice_flow(k, dp, dp_t) / exact - 1 == pytest.approx(-dp_t**2 / (4 * dp**2), rel=2e-3)
    assert orifice_flow(k, 1.0, dp_t) == pytest.approx(k / math.sqrt(dp_t), rel=1e-8)
    dps = np.linspace(-3e4, 3e4, 601)
    assert np.all(np.diff([orifice_flow(k, d, dp_t) for d in dps]) > 0)  # strictly increasing


def test_valve_rejects_non_physical_parameters_all_at_once():
    with pytest.raises(ParameterError) as info:
        Servovalve(ServovalveParameters(spool_gain=0.0, orifice_width=-1.0, port_volume_A=-1e-6))
    assert [p.name for p in info.value.problems] == ["spool_gain", "orifice_width", "port_volume_A"]
    with pytest.raises(ParameterError, match="supply_pressure = .* must exceed tank_pressure"):
        Servovalve(ServovalveParameters(supply_pressure=1e5, tank_pressure=2e5))


# --- cylinder ------------------------------------------------------------------------------

BIG = 1e5  # m^3: chambers so large that the pressures stay ~0 while the piston moves


def cylinder(**params):
    defaults = dict(chamber_volume_A=BIG, chamber_volume_B=BIG)
    defaults.update(params)
    cyl = Cylinder(CylinderParameters(**defaults))
    cyl.c_A = cyl.c_B = 0.0
    cyl.start(0.0)
    return cyl


def advance(cyl, steps, force=None):
    xs, vs = [], []
    for n in range(steps):
        if force is not None:
            cyl.F_ext = force(n * H)
        cyl.step(n * H, H)
        xs.append(cyl.x)
        vs.append(cyl.v)
    return np.array(xs), np.array(vs)


def test_stiction_holds_a_resting_piston_below_the_breakaway_force():
    cyl = cylinder()
    fs = cyl.params.breakaway_force
    x, v = advance(cyl, 2000, force=lambda t: 0.99 * fs)
    assert np.all(x == 0.0) and np.all(v == 0.0)
    assert cyl.F_friction == pytest.approx(-0.99 * fs)


def test_break_away_within_a_step_slides_against_coulomb_friction():
    """Chamber A pressurised through its line until the force passes F_s within a substep: from
    the break-away on the piston slides forward against F_c (no frictionless interval, no
    spurious stop)."""
    cyl = Cylinder(CylinderParameters())
    cyl.c_A = cyl.c_B = 0.0
    cyl.start(0.0)
    for n in range(400):
        cyl.c_A = 2e5 * min(1.0, n / 100)
        cyl.step(n * H, H)
        if cyl.x != 0.0:  # it has broken away (within this step or before)
            assert not cyl.stuck and cyl.v > 0.0
            assert cyl.F_friction == -cyl.params.coulomb_force
    assert cyl.x > 0.0


def test_coulomb_friction_sliding_then_sticking_without_reversal():
    """F_ext = 100 N > F_s: v = (F - F_c)/m t; then F_ext = 0: the piston decelerates at F_c/m,
    stops at the computed time and position, and stays (tolerance 1e-6 relative; the chambers'
    pressure force is below 1e-7 of the force here)."""
    cyl = cylinder()
    p = cyl.params
    m, fc, f = p.mass, p.coulomb_force, 100.0
    t_push = 0.02
    n_push = round(t_push / H)
    x, v = advance(cyl, n_push, force=lambda t: f)
    v0 = (f - fc) / m * (n_push * H)
    assert v[-1] == pytest.approx(v0, rel=1e-6)
    t_stop = v0 * m / fc
    n_more = round(2 * t_stop / H)
    x2, v2 = advance(cyl, n_more, force=lambda t: 0.0)
    stopped = int(np.argmax(v2 == 0.0))
    assert abs(stopped * H - t_stop) <= H
    assert np.all(v2[stopped:] == 0.0)                      # it sticks, it does not reverse
    assert np.all(v2 >= 0.0)
    x_stop = x[-1] + v0**2 / (2 * fc / m)
    assert x2[-1] == pytest.approx(x_stop, rel=1e-6)


def test_end_stop_holds_the_piston_and_releases_it_when_pulled_back():
    cyl = cylinder(stroke=0.01)
    x, v = advance(cyl, 4000, force=lambda t: 500.0)
    assert x.max() == pytest.approx(0.005, abs=0.0) and np.all(x <= 0.005)
    assert v[-1] == 0.0 and cyl.x == 0.005
    x, v = advance(cyl, 200, force=lambda t: -500.0)
    assert x[-1] < 0.005 and v[-1] < 0.0


def test_external_leakage_decays_the_trapped_pressure_exponentially():
    """Blocked ports, piston held: dp/dt = -beta C_e p / V, p = p0 exp(-beta C_e t / V) (tol 1e-8)."""
    ce = 1e-13
    cyl = Cylinder(CylinderParameters(external_leakage=ce, initial_pressure_A=1e6, initial_pressure_B=1e6))
    cyl.c_A, cyl.c_B, cyl.Zc_A, cyl.Zc_B = 0.0, 0.0, 1e30, 1e30
    cyl.start(0.0)
    n = 2000
    advance(cyl, n)
    rate = cyl.params.bulk_modulus * ce / cyl.params.chamber_volume_A
    assert cyl.p_A == pytest.approx(1e6 * math.exp(-rate * n * H), rel=1e-8)
    assert cyl.x == 0.0


def test_internal_leakage_equalises_the_chambers():
    """Piston held by friction, blocked ports: d(pA - pB)/dt = -beta C_i (1/V_A + 1/V_B)(pA - pB)."""
    ci = 1e-13
    cyl = Cylinder(CylinderParameters(internal_leakage=ci, friction_coefficient=10.0, initial_pressure_A=2e6))
    cyl.c_A, cyl.c_B, cyl.Zc_A, cyl.Zc_B = 0.0, 0.0, 1e30, 1e30
    cyl.start(0.0)
    n = 2000
    advance(cyl, n)
    p = cyl.params
    rate = p.bulk_modulus * ci * (1 / p.chamber_volume_A + 1 / p.chamber_volume_B)
    assert cyl.p_A - cyl.p_B == pytest.approx(2e6 * math.exp(-rate * n * H), rel=1e-8)
    assert cyl.p_A + cyl.p_B == pytest.approx(2e6, rel=1e-9)  # what leaves A arrives in B


def test_cylinder_motion_is_mirror_symmetric():
    plus, minus = cylinder(), cylinder()
    xp, vp = advance(plus, 500, force=lambda t: 80.0 * math.sin(200 * t) + 60.0)
    xm, vm = advance(minus, 500, force=lambda t: -(80.0 * math.sin(200 * t) + 60.0))
    np.testing.assert_array_equal(xp, -xm)
    np.testing.assert_array_equal(vp, -vm)


def test_cylinder_checks_that_the_chambers_keep_oil_over_the_stroke():
    with pytest.raises(ParameterError, match="chamber_volume_A = .* must exceed area\\*stroke/2"):
        Cylinder(CylinderParameters(stroke=10 * 0.0254))  # the thesis's 10-inch stroke empties a 2 in^3 chamber
    with pytest.raises(ParameterError, match="rod_diameter"):
        Cylinder(CylinderParameters(rod_diameter=0.05))


def test_thesis_chamber_pressures_for_the_load_pressure():
    """The load pressure of the friction force, P_L = F_c / A_p, is the thesis's 9 psi."""
    p = CylinderParameters()
    assert p.coulomb_force / p.area / PSI == pytest.approx(9.007, abs=1e-3)
