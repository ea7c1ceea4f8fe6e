"""Vapour cavities in the lumped volumes: the cylinder's chambers (and the valve's port volumes),
by the liquid-state form of models.cavitation: p = max(s, p_v), a cavity where s < p_v."""

from __future__ import annotations

import numpy as np
import pytest

from models import Cylinder, CylinderParameters, ParameterError, Servovalve, ServovalveParameters
from conftest import SCENARIOS
from models.cavitation import vapour_pressure_gauge
from orchestrator.core import runner

H = 1e-4


def pull(force, steps=3000, **params):
    """A frictionless piston pulled towards chamber B by ``force`` and then pushed back by it, its
    ports blocked (Zc = 1e18: no flow), chamber B a large volume (a soft spring): chamber A
    expands. Rows: t, x, v, p_A, p_B, cavity_volume_A."""
    defaults = dict(friction_coefficient=0.0, chamber_volume_B=1e-3)
    defaults.update(params)
    cyl = Cylinder(CylinderParameters(**defaults))
    cyl.c_A = cyl.c_B = 0.0
    cyl.Zc_A = cyl.Zc_B = 1e18
    cyl.start(0.0)
    rows = []
    for n in range(steps):
        cyl.F_ext = force if n < steps // 2 else -force
        cyl.step(n * H, H)
        rows.append((n * H + H, cyl.x, cyl.v, cyl.p_A, cyl.p_B, cyl.cavity_volume_A))
    return cyl, np.array(rows)


def test_a_chamber_that_expands_holds_vapour_pressure_and_conserves_its_mass():
    """Chamber A, blocked, expands under a 200 N pull: its pressure falls to p_v and stays there,
    exactly, while a cavity is open; the cavities open and collapse again and again as chamber B
    springs the piston back (9 times in 0.3 s). Without inflow the pressure equation conserves
    the liquid's mass rho(p) V ~ V exp(p/beta), and with a cavity the liquid's volume is V - V_cav
    at p_v: M = V exp(p/beta) - V_cav exp(p_v/beta) stays constant within 1e-6 of the largest
    cavity's volume (measured 1.8e-7, the RK4 substeps' error at the kinks)."""
    cyl, r = pull(200.0, cavitation="dvcm")
    p = cyl.params
    p_v = vapour_pressure_gauge(p.vapour_pressure, p.atmospheric_pressure)
    t, x, pa, cavity = r[:, 0], r[:, 1], r[:, 3], r[:, 5]
    assert pa.min() == p_v
    open_ = cavity > 0
    assert np.all(pa[open_] == p_v) and np.all(pa[~open_] >= p_v)
    assert np.sum(np.diff(open_.astype(int)) == 1) >= 5
    assert np.sum(np.diff(open_.astype(int)) == -1) >= 5
    volume = p.chamber_volume_A + p.area * x
    mass = volume * np.exp(pa / p.bulk_modulus) - cavity * np.exp(p_v / p.bulk_modulus)
    assert np.ptp(mass) < 1e-6 * cavity.max()
    assert cavity.max() > 1e-2 * p.chamber_volume_A   # the cavity is large: 1 % of the chamber


def test_without_it_the_chamber_goes_below_vacuum_and_warns():
    cyl, r = pull(200.0)
    assert r[:, 3].min() < -0.5e6 and r[:, 5].max() == 0.0
    assert any("below vacuum" in w for w in cyl.warnings)


def test_a_chamber_that_stays_above_vapour_pressure_is_as_without_cavitation():
    """A pull too weak to reach p_v: every state and output equal (==) to cavitation 'none'."""
    _, on = pull(0.5, cavitation="dvcm")
    _, off = pull(0.5)
    assert on[:, 3].min() > -9e4
    assert np.array_equal(on, off)


@pytest.mark.parametrize("name", ["initial_pressure_A", "initial_pressure_B"])
def test_a_chamber_cannot_start_below_vapour_pressure(name):
    with pytest.raises(ParameterError, match=f"{name} = -100000 Pa: gives a pressure"):
        Cylinder(CylinderParameters(cavitation="dvcm", **{name: -1e5}))
    Cylinder(CylinderParameters(**{name: -1e5}))  # without cavitation nothing bounds it


def closed_valve(steps, c_a, z_a, **params):
    """A closed valve (i = 0, critical centre: no edge open) whose port A sees the wave ``c_a``,
    ``z_a`` (port B blocked by a stiff wave at 0). Rows: t, p_A, q_A, cavity_volume_A."""
    valve = Servovalve(ServovalveParameters(**params))
    valve.i, valve.c_A, valve.Zc_A, valve.c_B, valve.Zc_B = 0.0, c_a, z_a, 0.0, 1e18
    valve.start(0.0)
    rows = []
    for n in range(steps):
        valve.step(n * H, H)
        rows.append((n * H + H, valve.p_A, valve.q_A, valve.cavity_volume_A))
    return valve, np.array(rows)


def test_a_valve_port_drained_by_its_line_holds_vapour_pressure_and_its_cavity_is_the_drained_volume():
    """A closed valve's port A (0.5 in^3) drained by a line whose wave is far below vacuum: the
    port falls to p_v, stays there exactly, and the cavity grows by the line's flow: with D the
    volume drained less what the liquid gave by expanding from 0 to p_v (V |p_v|/beta), the
    cavity is V (1 - exp(-D/V)) (= D to first order; the form of models.valve.metering's cavity), within
    1 % of that expansion volume (the RK4 substep across the kink at p_v; measured 0.5 %)."""
    z = 1e12
    valve, r = closed_valve(400, -5e6, z, cavitation="dvcm")
    p = valve.params
    p_v = vapour_pressure_gauge(p.vapour_pressure, p.atmospheric_pressure)
    t, pa, qa, cavity = r.T
    assert pa.min() == p_v and np.all(pa[cavity > 0] == p_v)
    open_ = cavity > 0
    expansion = p.port_volume_A * -p_v / p.bulk_modulus
    drained = -np.cumsum(qa * H) - expansion               # q_A < 0: out of the port into the line
    expected = -p.port_volume_A * np.expm1(-drained / p.port_volume_A)
    np.testing.assert_allclose(cavity[open_], expected[open_], rtol=0, atol=1e-2 * expansion)
    assert open_.sum() > 390 and cavity[-1] > 0.01 * p.port_volume_A


def test_a_valve_port_with_air_compresses_as_the_mixture():
    """A closed valve's port A with 1 % air, fed a constant flow (stiff wave): p_A follows
    dp/dt = beta_e(p) q / V (scipy, rtol 1e-12) within 1e-6 of its final value."""
    from scipy.integrate import solve_ivp
    from models.oil import effective_bulk_modulus
    flow = 2e-6
    valve, r = closed_valve(200, 1e14, 1e14 / flow, air_fraction=0.01)
    p = valve.params
    sol = solve_ivp(lambda s, y: [effective_bulk_modulus(y[0], p.bulk_modulus, 0.01, p.polytropic_exponent,
                                                         p.atmospheric_pressure) * flow / p.port_volume_A],
                    (0, r[-1, 0]), [0.0], rtol=1e-12, atol=1e-9, dense_output=True)
    ref = sol.sol(r[:, 0])[0]
    np.testing.assert_allclose(r[:, 1], ref, atol=1e-6 * ref[-1])
    assert ref[-1] > 1e5


def test_a_valve_without_port_volume_cannot_cavitate():
    with pytest.raises(ParameterError, match="port_volume_A = 0 m3: must be > 0 with cavitation on"):
        Servovalve(ServovalveParameters(cavitation="dvcm", port_volume_A=0.0))


def test_the_pulse_test_with_cavities_and_air_scenario(fmu_dir):
    """scenarios/pulse_test_cavitation_air.yaml through the FMUs (60 ms): the thesis's models
    take valve port A below vacuum; with cavities it holds exactly p_v while a cavity is open
    at port A and no recorded pressure is below p_v; with 0.1 % air as well the ringing is
    slower than the thesis's 109 Hz (by zero crossings of the velocity, 99.7 Hz measured)."""
    path = SCENARIOS / "pulse_test_cavitation_air.yaml"
    _, result = runner.simulate(runner.load(path, fmu_dir=fmu_dir, say=lambda message: None))
    p = ServovalveParameters()
    p_v = vapour_pressure_gauge(p.vapour_pressure, p.atmospheric_pressure)
    cavity = result["valve_cav.cavity_volume_A"]
    assert result["valve_none.A.p"].min() < -0.1013e6
    assert result["valve_cav.A.p"].min() == p_v and np.all(result["valve_cav.A.p"][cavity > 0] == p_v)
    assert 0 < cavity.max() < 1e-8 and result["valve_air.A.p"].min() > p_v

    def ringing(v):
        down = result.time[1:][(v[:-1] > 0) & (v[1:] <= 0)]
        return 1 / np.mean(np.diff(down))
    none, air = ringing(result["cylinder_none.v"]), ringing(result["cylinder_air.v"])
    assert 105 < none < 113 and 95 < air < 0.95 * none
