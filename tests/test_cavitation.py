"""Vapour cavities (models/cavitation.py, models/line_cavitation.py) against the wave timing, a
rigid-column estimate and the exact discrete mass balance; the defaults unchanged.

The runs are a reservoir (PressureSource at end a), a line and a valve (FlowSource at end b
whose flow steps from -Q0, drawn from the line, to 0 at ``t_c``: an instantaneous closure), the
line starting in the steady flow Q0 (``initial_flow``). They are coupled by hand as the master
couples them (p, q from the Q-type sides to the line, c, Zc back, every component stepped from
the same values), so that every interior node and every port is seen at every step.

The discrete mass balance. With the line's step ``h``, its impedance ``Zc`` (``A L/beta = N h/Zc``
exact), ``B = Zc + R dx/2``, ``Bm = Zc - R dx/2``, the C+ and C- relations of every node (two
flows ``Qu``, ``Qd`` at a cavity, :mod:`models.line.cavitation`) and ``p = c - B q`` at both ends
give, summed over the nodes (the interior ones move on from their neighbours one step earlier,
the end ones from the wave published a step earlier),

    S(n+1) - S(n) = -(Bm q(n) + B q(n+1))/2 + (Bm D(n) + B D(n+1))/2,

with ``S = sum P_1..P_N-1 + (p_a + p_b)/2`` (the trapezoidal sum of the node pressures), ``q =
q_a + q_b`` the flows out of the line at its ends (the line's inputs at ``t_n``) and ``D`` the
sum over the nodes of ``Qd - Qu``, which grows the cavities: ``h D(n+1) = Vi(n+1) - Vi(n)`` (psi
= 1). Multiplied by ``h/Zc`` and telescoped, the content

    M(n) = (h/Zc) S(n) - Vi(n) + (h B/(2 Zc)) q(n) + (1 - B/(2 Zc)) (Vi(n) - Vi(n-1))

changes by exactly ``-h q(n)`` per step: the compressed liquid of the nodes (trapezoidal), less
the cavities, with two terms that telescope (each step's flows enter the sum half at the start
and half at the end of the step, weighted by ``Bm`` and ``B``). The valve's cavity ``Vb`` takes
the flow ``q_b`` at the end of its step and the source's flow ``Q``, ``Vb(n+1) = Vb(n) - h (q_b(n+1)
+ Q(n+1))``, so the whole system's

    W(n) = M(n) - Vb(n) - h q_b(n) + h sum_{m<n} q_a(m) - h sum_{m=1..n} Q(m)

(what the line and the valve hold, what went to the reservoir, less what the source delivered)
is constant. :func:`test_the_line_conserves_its_discrete_content_exactly` checks the identity on
a line without cavities first, and that the plain trapezoidal balance is not it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from conftest import INCH, SCENARIOS
from models import (FlowSource, FlowSourceParameters, Line, LineParameters, ParameterError, PressureSource,
                    PressureSourceParameters)
from models.cavitation import PortCavity, vapour_cavity
from models.constants import ATMOSPHERIC_PRESSURE, VAPOUR_PRESSURE
from models.line.friction import SteadyFriction

P_V = VAPOUR_PRESSURE - ATMOSPHERIC_PRESSURE  # the cavity's gauge pressure, -98.3 kPa
BORE = 0.25 * INCH
AREA = math.pi * BORE**2 / 4


@dataclass
class Run:
    """One coupled run: per communication point the ports, the interior nodes and the cavities."""

    line: Line
    t: np.ndarray
    ports: np.ndarray     # p_a, q_a, p_b, q_b, c_a, c_b
    nodes: np.ndarray     # P_1 .. P_N-1
    cavities: np.ndarray  # line's total, valve's
    delivered: np.ndarray  # the valve's flow Q into the line
    t_close: float

    @property
    def h(self) -> float:
        return self.line.h


def closure(friction="none", cavitation="dvcm", v0=3.0, p_res=0.0, length=200 * INCH, sections=8,
            steps=600, close_after=10, q_a_step=None) -> Run:
    """Reservoir at ``p_res`` -- line in the steady flow ``v0 A`` -- valve closing at once after
    ``close_after`` steps; ``q_a_step``: a flow source at end a instead of the reservoir."""
    q0 = v0 * AREA
    line = Line(LineParameters(length=length, diameter=BORE, sections=sections, friction=friction,
                               cavitation=cavitation, initial_pressure=p_res, initial_flow=q0))
    h = line.h
    t_close = close_after * h
    if q_a_step is None:
        left = PressureSource(PressureSourceParameters(pressure=p_res, initial_pressure=p_res))
    else:
        left = FlowSource(FlowSourceParameters(initial_flow=q0, flow=q_a_step, start_time=3.5 * h))
    valve = FlowSourceParameters(initial_flow=-q0, flow=0.0, start_time=t_close, cavitation=cavitation)
    right = FlowSource(valve)
    line.start(0.0)  # the C-type side first: the sources start from its waves, as the master does
    left.c_port, left.Zc_port, right.c_port, right.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
    left.start(0.0)
    right.start(0.0)
    ports, nodes, cavities = [], [], []
    for n in range(steps + 1):
        line.p_a, line.q_a, line.p_b, line.q_b = left.p_port, left.q_port, right.p_port, right.q_port
        left.c_port, left.Zc_port, right.c_port, right.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
        ports.append((line.p_a, line.q_a, line.p_b, line.q_b, line.c_a, line.c_b))
        nodes.append([line.friction.node_pressure(i) for i in range(1, sections)])
        cavities.append((line.cavity_volume, right.cavity_volume))
        if n < steps:
            for model in (line, left, right):
                model.step(n * h, h)
    t = np.arange(steps + 1) * h
    return Run(line, t, np.array(ports), np.array(nodes), np.array(cavities),
               np.array([valve.value(x) for x in t]), t_close)


def content(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """The line's content ``M`` and the whole system's ``W`` (module docstring) at every point."""
    line, h = run.line, run.h
    zc, b = line.params.impedance, line.B
    pa, qa, pb, qb = run.ports[:, :4].T
    vi, vb = run.cavities.T
    s = run.nodes.sum(axis=1) + 0.5 * (pa + pb)
    m = h / zc * s - vi + h * b / (2 * zc) * (qa + qb) + (1 - b / (2 * zc)) * np.diff(vi, prepend=0.0)
    out = h * np.concatenate([[0.0], np.cumsum(qa[:-1])])
    delivered = h * np.concatenate([[0.0], np.cumsum(run.delivered[1:])])
    return m, m - vb - h * qb + out - delivered


def first_cavity(run: Run) -> tuple[int, int]:
    """The points at which the valve's cavity first opens and first closes again."""
    vb = run.cavities[:, 1]
    opened = int(np.argmax(vb > 0))
    assert vb[opened] > 0, "no cavity opened"
    closed = opened + int(np.argmax(vb[opened:] == 0))
    assert closed > opened, "the cavity did not collapse within the run"
    return opened, closed


def test_the_line_conserves_its_discrete_content_exactly():
    """Without cavities (a flow source at each end, steps at both, steady friction): M(n) + h
    sum_{m<n} q(m) is constant to 1e-12 of the line's content A L (round-off), while the plain
    trapezoidal balance, (h/Zc) S against the trapezoidal integral of the end flows, is off by
    more than 1e-8 of it at the flow steps, ten times the issue's tolerance: the identity is the
    scheme's own, not any sum that looks right."""
    run = closure(friction="steady", cavitation="none", v0=0.5, p_res=1e6, steps=300, q_a_step=0.0)
    m, _ = content(run)
    pa, qa, pb, qb = run.ports[:, :4].T
    total = m + run.h * np.concatenate([[0.0], np.cumsum((qa + qb)[:-1])])
    volume = run.line.params.volume
    assert np.abs(total - total[0]).max() <= 1e-12 * volume
    s = run.nodes.sum(axis=1) + 0.5 * (pa + pb)
    q = qa + qb
    naive = run.h / run.line.params.impedance * s + run.h * np.concatenate([[0.0], np.cumsum(0.5 * (q[:-1] + q[1:]))])
    assert np.abs(naive - naive[0]).max() > 1e-8 * volume


@pytest.mark.parametrize("friction", ["none", "steady"])
def test_a_fast_closure_opens_a_cavity_at_the_valve_2L_over_c0_later_and_conserves_mass(friction):
    """3 m/s from a reservoir (0 gauge without friction; 0.3 MPa with it, so that the steady
    friction drop leaves the valve side above the vapour pressure) through 200 in: the Joukowsky
    2.8 MPa of the closure comes back from the reservoir 2.8 MPa lower, below p_v. The valve's
    cavity opens exactly 2 L/c0 after the closure (within one step: the issue's tolerance); no
    pressure anywhere (the 7 interior nodes, both ends) is ever below p_v, while the same run
    without cavitation goes 2 MPa below it; the system's content W is constant to 1e-9 of the
    line's content A L (the issue's tolerance; it holds to round-off)."""
    run = closure(friction=friction, p_res=0.0 if friction == "none" else 0.3e6)
    opened, closed = first_cavity(run)
    assert abs(run.t[opened] - (run.t_close + 2 * run.line.params.wave_travel_time)) <= run.h * (1 + 1e-9)
    assert run.cavities[:opened, 1].max() == 0.0
    lowest = min(run.nodes.min(), run.ports[:, 0].min(), run.ports[:, 2].min())
    assert lowest >= P_V
    unbounded = closure(friction=friction, cavitation="none", p_res=0.0 if friction == "none" else 0.3e6)
    assert unbounded.ports[:, 2].min() < P_V - 2e6
    _, w = content(run)
    assert np.abs(w - w[0]).max() <= 1e-9 * run.line.params.volume


def test_the_first_collapse_comes_when_the_rigid_column_estimate_says():
    """Rigid-column estimate (lossless line, reservoir at 0 gauge): when the cavity opens, the
    wave reflected at the reservoir has reversed the flow, so the column of length L leaves the
    valve at v0 = 3 m/s; the pressure difference p_res - p_v = 98.3 kPa across it decelerates it
    at a = (p_res - p_v)/(rho L); the cavity's volume A (v0 t - a t^2/2) is back to 0 after
    T = 2 v0/a = 2 rho L v0/(p_res - p_v) = 0.258 s, 28 wave periods 2 L/c0, long enough for the
    estimate to hold. Tolerance 10 % (the issue's); the cavity's volume at its largest within
    10 % of the estimate's A v0^2/(2 a) too."""
    run = closure(steps=520)
    opened, closed = first_cavity(run)
    p = run.line.params
    a = (0.0 - P_V) / (p.density * p.length)
    estimate = 2 * 3.0 / a
    assert estimate / (2 * p.wave_travel_time) > 20
    assert run.t[closed] - run.t[opened] == pytest.approx(estimate, rel=0.10)
    assert run.cavities[:, 1].max() == pytest.approx(AREA * 3.0**2 / (2 * a), rel=0.10)


@pytest.mark.parametrize("friction", ["none", "steady"])
def test_a_closure_that_stays_above_vapour_pressure_equals_cavitation_none(friction):
    """1 m/s from a reservoir at 2 MPa: the valve side swings down to 1.1 MPa (2 MPa less the
    Joukowsky 0.93 MPa, with friction a little less), never near p_v. With cavitation on, every
    port value, wave and interior node pressure at every step is identical (==) to the run
    without it, and no cavity ever opens."""
    on = closure(friction=friction, v0=1.0, p_res=2e6, steps=200)
    off = closure(friction=friction, cavitation="none", v0=1.0, p_res=2e6, steps=200)
    assert np.array_equal(on.ports, off.ports) and np.array_equal(on.nodes, off.nodes)
    assert not on.cavities.any()
    assert off.ports[:, 2].min() < 1.2e6  # the swing was there


@pytest.mark.parametrize("friction", ["steady", "none", "unsteady"])
def test_an_initial_flow_is_a_steady_state_with_the_poiseuille_drop(friction):
    """A line started in the flow Q0 between a reservoir at 1 MPa and a flow source drawing Q0
    stays as it started (every port and node within 1e-9 of its first value over 200 steps), and
    the drop along it is the Hagen-Poiseuille R L Q0 (R = 128 mu/(pi D^4); 0 without friction)
    to 1e-12."""
    q0 = 1e-5
    params = LineParameters(length=100 * INCH, sections=6, friction=friction, initial_pressure=1e6,
                            initial_flow=q0)
    line = Line(params)
    left = PressureSource(PressureSourceParameters(pressure=1e6, initial_pressure=1e6))
    right = FlowSource(FlowSourceParameters(flow=-q0, initial_flow=-q0))
    line.start(0.0)
    left.c_port, left.Zc_port, right.c_port, right.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
    left.start(0.0)
    right.start(0.0)
    rows = []
    for n in range(200):
        line.p_a, line.q_a, line.p_b, line.q_b = left.p_port, left.q_port, right.p_port, right.q_port
        left.c_port, left.Zc_port, right.c_port, right.Zc_port = line.c_a, line.Zc_a, line.c_b, line.Zc_b
        rows.append([left.p_port, left.q_port, right.p_port, right.q_port, line.p_mid])
        for model in (line, left, right):
            model.step(n * line.h, line.h)
    rows = np.array(rows)
    scale = np.array([1e6, q0, 1e6, q0, 1e6])
    assert np.abs(rows - rows[0]).max(axis=0) / scale == pytest.approx(np.zeros(5), abs=1e-9)
    drop = 128 * params.viscosity / (math.pi * params.diameter**4) * params.length * q0 if friction != "none" else 0
    assert rows[0, 0] - rows[0, 2] == pytest.approx(drop, rel=1e-12, abs=1e-12)
    assert rows[0, 1] == pytest.approx(-q0, rel=1e-12) and rows[0, 3] == q0


def test_a_lumped_volume_cavity_by_the_continuous_state():
    """The form offered for a lumped volume V (valve port, chamber): its pressure state s
    integrates the net flow, ds/dt = -beta Q/V, and p = max(s, p_v), cavity (V/beta) max(p_v - s,
    0) (vapour_cavity with C = V/beta). Emptied at Q from p0 = 1 MPa, then refilled at Q from
    t1: analytic, the cavity opens at t_o = V (p0 - p_v)/(beta Q), its volume is Q (t - t_o) until
    t1 and then Q (2 t1 - t_o - t), 0 again at 2 t1 - t_o; the liquid (V/beta) p less the cavity
    is (V/beta) s at every point. All to 1e-12."""
    v, beta, q, p0 = 1e-5, 1.0342e9, 1e-4, 1e6
    t_open = v * (p0 - P_V) / (beta * q)
    t1 = 3 * t_open
    t = np.linspace(0.0, 6 * t_open, 601)
    s = p0 - beta * q / v * np.where(t < t1, t, 2 * t1 - t)  # the state integrated (exactly, here)
    p, cavity = vapour_cavity(s, P_V, v / beta)
    expected = np.clip(np.where(t < t1, q * (t - t_open), q * (2 * t1 - t_open - t)), 0.0, None)
    assert np.abs(cavity - expected).max() <= 1e-12 * q * t1
    assert np.all(p >= P_V) and np.all(p[cavity == 0] == s[cavity == 0])
    assert np.abs(v / beta * p - cavity - v / beta * s).max() <= 1e-12 * v / beta * p0


def test_a_port_cavity_grows_by_the_flow_the_wave_brings_and_fills_exactly():
    """A blocked port (q = 0) under a wave 1 MPa below p_v: held at p_v, it takes q = (c - p_v)/Zc
    and its cavity grows by -q h a step; under a wave far above p_v the cavity's volume V is
    filled in one step (q = V/h into the port) at the pressure c - Zc q >= p_v, and then the port
    is blocked again at p = c exactly. To 1e-12."""
    zc, h = 1e10, 1e-4
    cavity = PortCavity(P_V)
    p, q = cavity.step(P_V - 1e6, zc, 0.0, h)
    assert p == P_V and q == pytest.approx(-1e6 / zc, rel=1e-15)
    assert cavity.volume == pytest.approx(1e6 / zc * h, rel=1e-12)
    v = cavity.volume
    p, q = cavity.step(P_V + 1e7, zc, 0.0, h)  # enough to close it: the collapse step
    assert cavity.volume == 0.0 and p >= P_V
    assert q * h == pytest.approx(v, rel=1e-12)  # the flow from the line into the port fills the cavity
    assert cavity.step(P_V + 1e7, zc, 0.0, h) == (P_V + 1e7, 0.0)


def test_cavitation_none_keeps_todays_objects_and_methods():
    """With the defaults the line's interior is today's steady-friction strategy itself and the
    flow source steps with the class's own method: the code path of before, not a variant with
    zero cavities (the values equal the commit before cavitation bit for bit; tests elsewhere
    pin them)."""
    line = Line(LineParameters())
    assert type(line.friction) is SteadyFriction and line.cavity_volume == 0.0
    source = FlowSource(FlowSourceParameters())
    assert "step" not in vars(source) and "start" not in vars(source) and source.cavity_volume == 0.0
    assert "step" in vars(FlowSource(FlowSourceParameters(cavitation="dvcm")))


@pytest.mark.parametrize("changes, name, text", [
    (dict(friction="unsteady"), "cavitation", "friction 'steady' or 'none'"),
    (dict(initial_pressure=-1e5), "initial_pressure", "below the vapour pressure -98325 Pa gauge"),
    (dict(initial_pressure=0.0, initial_flow=1e-3), "initial_pressure", "below the vapour pressure"),
    (dict(vapour_pressure=-1.0), "vapour_pressure", ">= 0"),
    (dict(cavitation="on"), "cavitation", "'none', 'dvcm'"),
    (dict(initial_flow=1e300), "initial_flow", "far outside any physical flow"),
])
def test_bad_cavitation_parameters_are_named(changes, name, text):
    """Unsteady friction with cavities, a start below the vapour pressure (also through the
    friction drop of an initial flow), a negative absolute pressure, an unknown model, an initial
    flow that overflows: each a ParameterError naming the parameter and what to change."""
    with pytest.raises(ParameterError) as raised:
        Line(LineParameters(**{"cavitation": "dvcm", **changes}))
    assert [p.name for p in raised.value.problems] == [name]
    assert text in str(raised.value)


def test_the_water_hammer_scenario_shows_the_cavity_through_the_fmus():
    """scenarios/water_hammer_cavitation.yaml through the FMUs equals its in-process run (to the
    bit); with cavities the valve side stays at or above p_v and its cavity opens 2 L/c0 after the
    closure; without, it falls below vacuum and the run warns of it."""
    from orchestrator.core import runner

    system = runner.load(SCENARIOS / "water_hammer_cavitation.yaml", say=lambda message: None)
    prepared, result = runner.simulate(system, "fmu")
    _, in_process = runner.simulate(system, "in-process")
    assert np.array_equal(result.data, in_process.data)
    t, p, volume = result.time, result["valve_dvcm.port.p"], result["valve_dvcm.cavity_volume"]
    assert p.min() == pytest.approx(P_V, abs=1e-6) and result["valve_none.port.p"].min() < -2e6
    opened = t[np.argmax(volume > 0)]
    assert abs(opened - (5e-3 + 2 * prepared.lines["line_dvcm"].wave_travel_time)) <= prepared.step * (1 + 1e-9)
    assert any(w.startswith("valve_none: port.p") and "below vacuum" in w for w in result.warnings)
    assert not any(w.startswith("valve_dvcm") for w in result.warnings)
