"""The servovalve's null region (models.valve.metering, models.valve.edges): lap, dead band, null leakage, their linearisation.

The valve is driven directly through its port inputs where that is exact (a port of no volume
that sees an impedance ``Zc = 1e30`` is blocked: its pressure is solved algebraically with a
flow of ``(c - p)/Zc``, nothing), and co-simulated where the P and T nodes take part.
"""

from __future__ import annotations

import math

import pytest

from models import CylinderParameters, Servovalve, ServovalveParameters
from models.linear import operating_point
from models.numerics import orifice_flow

H = 5.7e-5
BLOCKED = 1e30
"""[Pa*s/m^3] the impedance of a blocked port."""
KI = ServovalveParameters().spool_gain
PS = ServovalveParameters().supply_pressure
UNDERLAP = 2.54e-6  # 0.0001 in, a servovalve's usual underlap


def blocked_load_pressure(current, **params):
    """``P_L = p_A - p_B`` [Pa] of the valve at ``current`` with A and B blocked (ports of no volume)."""
    valve = Servovalve(ServovalveParameters(port_volume_A=0.0, port_volume_B=0.0, **params))
    valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = current, 0.0, 0.0, BLOCKED, BLOCKED
    valve.start(0.0)
    valve.step(0.0, H)
    assert abs(valve.q_A) < 1e-20 and abs(valve.q_B) < 1e-20  # blocked
    return valve.p_A - valve.p_B


@pytest.mark.parametrize("leakage", [0.0, 2e-7])
def test_blocked_port_pressure_gain_at_null_is_the_underlap_orifice_models(leakage):
    """dP_L/di at null, A and B blocked, Pt = 0, against the analytic gain of four equal turbulent
    edges (tolerance 1 %, the issue's; measured: 0.0035 %).

    Derivation. The edges P->A and B->T open ``a1 = u0 + x``, P->B and A->T ``a2 = u0 - x``
    (``u0 = u + x_l``: the underlap and the leakage opening, which adds to every edge). A blocked
    port passes no flow, so at A ``Cd w a1 sqrt(2 (Ps - p_A)/rho) = Cd w a2 sqrt(2 p_A/rho)``:
    ``p_A = Ps a1^2/(a1^2 + a2^2)``, and by symmetry ``p_B = Ps - p_A``. Then

        P_L = Ps (a1^2 - a2^2)/(a1^2 + a2^2) = 2 Ps u0 x/(u0^2 + x^2),

    whose slope at ``x = 0`` is ``2 Ps/u0``; with ``x = Ki i``, ``dP_L/di = 2 Ps Ki/u0``. Check of
    the derivation beyond the slope: ``P_L`` at ``x = u0/2`` is ``0.8 Ps`` (to the orifices'
    regularisation, ``dp_t^2/(4 dp^2)`` = 1e-4 at the 0.5 MPa the smaller drop has there; 0.1 %).
    """
    params = dict(underlap=UNDERLAP, null_leakage=leakage)
    u0 = UNDERLAP + ServovalveParameters(**params).edges().leakage
    di = 1e-3 * u0 / KI  # a secant over 0.1 % of the underlap: P_L's cubic term is 1e-6 of it
    gain = (blocked_load_pressure(di, **params) - blocked_load_pressure(-di, **params)) / (2 * di)
    analytic = 2 * PS * KI / u0
    assert gain == pytest.approx(analytic, rel=0.01)
    assert gain == pytest.approx(analytic, rel=1e-4)  # what it is: 3.5e-5, the orifices' regularisation
    half = 0.5 * u0 / KI
    assert blocked_load_pressure(half, **params) == pytest.approx(0.8 * PS, rel=1e-3)


def test_overlap_gives_a_dead_band_with_no_flow_and_then_opens_as_a_shifted_critical_centre():
    """Overlap u < 0: within |x_v| < -u no edge opens: ports of no volume between lines at 1 and
    2 MPa pass exactly no flow (p = c, q = 0, whatever the current in the band); a null leakage
    opens it (a flow). Beyond the band the valve passes what the critical centre passes at
    |x_v| - |u| (1e-12: the same orifice law on the same opening)."""
    overlap = -5 * UNDERLAP
    band = -overlap / KI
    for current, leakage in ((0.0, 0.0), (0.9 * band, 0.0), (-0.999 * band, 0.0), (0.5 * band, 1e-7)):
        valve = Servovalve(ServovalveParameters(underlap=overlap, null_leakage=leakage, port_volume_A=0.0,
                                                port_volume_B=0.0))
        valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = current, 1e6, 2e6, 1e10, 1e10
        valve.start(0.0)
        valve.step(0.0, H)
        if leakage:
            assert valve.q_A < -1e-9 and valve.q_B > 1e-9  # the leak fills A (at 1 MPa), drains B (at 2)
        else:
            assert (valve.p_A, valve.q_A, valve.p_B, valve.q_B) == (1e6, 0.0, 2e6, 0.0)
    opening = 3 * UNDERLAP
    for sign in (1, -1):
        shifted = _valve_at(sign * (-overlap + opening) / KI, underlap=overlap)
        critical = _valve_at(sign * opening / KI)
        assert shifted == pytest.approx(critical, rel=1e-12)


def _valve_at(current, **params):
    valve = Servovalve(ServovalveParameters(**params))
    valve.i, valve.c_A, valve.c_B, valve.Zc_A, valve.Zc_B = current, 1.0e6, 1.0e6, 1e10, 1e10
    valve.start(0.0)
    for n in range(400):
        valve.step(n * H, H)
    return valve.p_A, valve.p_B, valve.q_A, valve.q_B


def test_defaults_take_the_critical_centres_own_code_and_the_full_metering_agrees_with_it():
    """Lap and leakage 0, P and T unconnected: the valve steps with the critical centre's code
    (no step of its own chosen at start). The full metering (models.valve.metering) on the same valve
    computes the same to round-off (1e-12): two implementations of one law."""
    default = Servovalve(ServovalveParameters())
    default.i, default.c_A, default.c_B, default.Zc_A, default.Zc_B = 5e-3, 1.7e6, 1.7e6, 2.9e10, 2.9e10
    default.start(0.0)
    assert "step" not in vars(default)
    metered = Servovalve(ServovalveParameters())
    metered.i, metered.c_A, metered.c_B, metered.Zc_A, metered.Zc_B = 5e-3, 1.7e6, 1.7e6, 2.9e10, 2.9e10
    metered.start(0.0)
    metered._start_metered(False, False)  # the full metering with a zero lap and leakage
    assert vars(metered)["step"] == metered._metered_step
    for n in range(2000):
        for valve in (default, metered):
            valve.c_A = 1.7e6 + 1e3 * (n % 7)
            valve.step(n * H, H)
    for name in ("p_A", "p_B", "q_A", "q_B", "x_v"):
        assert getattr(metered, name) == pytest.approx(getattr(default, name), rel=1e-12), name
    assert (default.p_P, default.q_P, default.p_T, default.q_T) == (PS, 0.0, 0.0, 0.0)  # unconnected: ideal
    assert "step" in vars(_started(underlap=1e-6)) and "step" in vars(_started(null_leakage=1e-7))


def _started(**params):
    valve = Servovalve(ServovalveParameters(**params))
    valve.Zc_A = valve.Zc_B = 2.9e10
    valve.start(0.0)
    return valve


def test_an_overlap_the_spool_cannot_cross_is_refused():
    stroke = KI * ServovalveParameters().rated_current
    problems = ServovalveParameters(underlap=-stroke).problems()
    assert [p.name for p in problems] == ["underlap"]
    assert "never opens" in str(problems[0])
    assert ServovalveParameters(underlap=-0.99 * stroke).problems() == []
    assert [p.name for p in ServovalveParameters(null_leakage=-1e-6).problems()] == ["null_leakage"]


@pytest.mark.parametrize("underlap", [0.0, UNDERLAP])
def test_null_leakage_is_the_parameter_at_supply_and_tank_pressure(underlap):
    """The valve at null, A and B blocked, P and T connected (their pressures states with their
    port volumes) to stiff lines (Zc = 1e8 Pa s/m^3) held at supply_pressure and tank_pressure
    (0). At steady state the flow drawn at P, all returned at T, is null_leakage (plus, with an
    underlap, the underlap's own null flow 2 Cd w u sqrt((Ps - Pt)/rho)) at the node pressures
    the stiff lines leave (P 30-80 Pa below Ps, T as much above 0: 2e-5 less flow; 1e-4), and
    exactly (1e-9) what the sizing of the openings says it is there,
    ``(Q_n/F((Ps - Pt)/2) + 2 Cd w u sqrt(2/rho)) F((p_P - p_T)/2)``, F the regularised orifice
    law per unit coefficient, linear in the opening."""
    leakage = 3e-7  # 0.018 L/min
    p = ServovalveParameters(underlap=underlap, null_leakage=leakage, port_volume_A=0.0, port_volume_B=0.0)
    valve = Servovalve(p)
    valve.c_A = valve.c_B = 0.0
    valve.Zc_A = valve.Zc_B = BLOCKED
    valve.c_P, valve.Zc_P, valve.c_T, valve.Zc_T = PS, 1e8, 0.0, 1e8
    valve.start(0.0)
    for n in range(40):
        valve.step(n * H, H)
    cdw, rho, dp_t = p.discharge_coefficient * p.orifice_width, p.density, p.transition_pressure
    assert valve.q_P == pytest.approx(leakage + 2 * cdw * underlap * math.sqrt(PS / rho), rel=1e-4)
    per_coefficient = orifice_flow(1.0, (valve.p_P - valve.p_T) / 2, dp_t)
    exact = (leakage / orifice_flow(1.0, PS / 2, dp_t) + 2 * cdw * underlap * math.sqrt(2 / rho)) * per_coefficient
    assert valve.q_P == pytest.approx(exact, rel=1e-9)
    assert -valve.q_T == pytest.approx(valve.q_P, rel=1e-9)  # all of it returns to T
    assert PS - valve.p_P == pytest.approx(1e8 * valve.q_P, rel=1e-6)
    assert valve.p_A == pytest.approx((valve.p_P + valve.p_T) / 2, rel=1e-9)  # blocked ports halfway
    assert valve.p_B == pytest.approx(valve.p_A, rel=1e-12)


def test_the_linear_models_flow_pressure_coefficient_includes_the_underlap():
    """models.linear.operating_point at null with an underlap, no friction (P_L = 0): the
    open-centre valve's null coefficients (module docstring of models.valve.edges)
    K_i = 2 Cd w Ki sqrt(Ps/rho) and K_c = Cd w u sqrt(Ps/rho)/Ps to 1e-12; the pressure gain
    they give a blocked load, K_i/K_c, is the co-simulated valve's (1 %; measured 0.0035 %);
    with the defaults (K_c = 0 at null) nothing changed."""
    valve = ServovalveParameters(underlap=UNDERLAP)
    cylinder = CylinderParameters(friction_coefficient=0.0)
    op = operating_point(valve, cylinder, 0.0)
    cdw, rho = valve.discharge_coefficient * valve.orifice_width, valve.density
    assert op.flow_gain == pytest.approx(2 * cdw * KI * math.sqrt(PS / rho), rel=1e-12)
    assert op.flow_pressure == pytest.approx(cdw * UNDERLAP * math.sqrt(PS / rho) / PS, rel=1e-12)
    di = 1e-3 * UNDERLAP / KI
    simulated = (blocked_load_pressure(di, underlap=UNDERLAP) - blocked_load_pressure(-di, underlap=UNDERLAP)) / (2 * di)
    assert op.flow_gain / op.flow_pressure == pytest.approx(simulated, rel=0.01)
    default = operating_point(ServovalveParameters(), cylinder, 0.0)
    assert default.flow_pressure == 0.0
    assert default.flow_gain == pytest.approx(cdw * KI * math.sqrt(PS / rho), rel=1e-15)
    # beyond the underlap the closing edges are shut: the critical centre's coefficients at x_v - ...
    far = operating_point(valve, cylinder, 10e-3)
    assert far.flow_gain == pytest.approx(default.flow_gain, rel=1e-12)
    critical = operating_point(ServovalveParameters(), cylinder, 10e-3 + UNDERLAP / KI)
    assert far.flow_pressure == pytest.approx(critical.flow_pressure, rel=1e-12)


def test_leakage_opening_meets_the_parameter_with_the_regularised_orifice_law():
    p = ServovalveParameters(null_leakage=3e-7)
    edges = p.edges()
    k = p.discharge_coefficient * p.orifice_width * math.sqrt(2 / p.density)
    assert 2 * orifice_flow(k * edges.leakage, PS / 2, p.transition_pressure) == pytest.approx(3e-7, rel=1e-15)
