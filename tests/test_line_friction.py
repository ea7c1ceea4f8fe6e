"""Unsteady (frequency-dependent) laminar friction in the MOC line (models.line.weighting,
models.line) against Zielke's exact weighting function and the exact laminar line."""

from __future__ import annotations

import numpy as np
import pytest

from models import Line, LineParameters
from models.line import weighting as fr
from models.linear import blocked_line_step

INCH = 0.0254


@pytest.mark.parametrize("name,dtau,limit", [("zielke", 1.3e-4, 0.01), ("zielke", 2.6e-3, 0.01),
                                             ("trikha", 1.3e-4, 0.013), ("trikha", 2.6e-3, 0.013)])
def test_weighting_function_transform_against_zielke(name, dtau, limit, capsys):
    # sum m_k/(s + n_k) against W_hat(s) = (s (N - 1) - 8)/(4 s) at s = j w r^2/nu, from 0.01 up
    # to the Nyquist frequency of the step, pi/dtau (10-inch and 200-inch thesis lines, 4 sections).
    # The zielke set (term count from the step) is within 1 % everywhere; Trikha's three terms
    # within 1.3 % up to s = 10 and, stated, up to 31 % off at s = 1000 (its documented range).
    s = 1j * np.logspace(-2, np.log10(np.pi / dtau), 600)
    w = fr.weighting(name, dtau)
    err = np.abs(w.transform(s) - fr.exact_transform(s)) / np.abs(fr.exact_transform(s))
    band = np.abs(s) <= (np.pi / dtau if name == "zielke" else 10.0)
    with capsys.disabled():
        print(f"\n  {name}, dtau {dtau:g}, {len(w.n)} terms: worst relative error {err[band].max():.2e} in its band, "
              f"{err.max():.2e} up to pi/dtau")
    assert err[band].max() < limit
    if name == "trikha":
        assert err[np.abs(s) <= 1000].max() < 0.32


def test_exact_series_is_zielkes():
    # W_hat = sum 1/(s + j_{2,k}^2) exactly: 20 000 terms leave 1/(pi^2 20 000) = 5e-6
    from scipy.special import jn_zeros

    z = jn_zeros(2, 20000) ** 2
    for s in (0.1, 10.0, 1000.0, 100j, 1e4j):
        assert abs(np.sum(1 / (s + z)) - fr.exact_transform(s)) < 6e-6


def drive_blocked_at_b(params, steps, pressure=1.0):
    """A unit pressure step at end a (a pressure source), end b blocked (no flow), with the TLM
    timing of a master: a wave published at t_k reaches the Q-type end at t_(k+1)."""
    line = Line(params)
    line.start(0.0)
    h = params.communication_step
    ca, cb = line.c_a, line.c_b
    out = []
    for k in range(steps):
        line.p_a, line.q_a = pressure, (ca - pressure) / line.Zc_a
        line.p_b, line.q_b = cb, 0.0
        out.append(cb)
        published = (line.c_a, line.c_b)
        line.step(k * h, h)
        ca, cb = published
    return np.arange(steps) * h, np.array(out)


def test_blocked_200_inch_line_unsteady_friction_matches_the_exact_line():
    # The thesis's 200-inch line (Table II oil, 1/4 in), 64 sections, a pressure step at a, b
    # blocked: over the first five wave periods (20 L/c0) the far-end pressure with unsteady
    # friction is within 3 % of the step of the exact laminar line (Bessel transfer matrix,
    # inverted numerically), away from the fronts (0.1 L/c0 either side of each arrival, where the
    # grid's sharp step meets the exact, smoothed front). Steady friction is under-damped: off by
    # more than half the step there (its plateaus keep twice the exact amplitude by the 3rd period).
    periods = 5
    results = {}
    for friction in ("unsteady", "steady"):
        p = LineParameters(length=200 * INCH, sections=64, friction=friction)
        tt = p.wave_travel_time
        t, y = drive_blocked_at_b(p, periods * 4 * p.sections + 1)
        te, ye = blocked_line_step(p, t[-1])
        err = np.abs(y - np.interp(t, te, ye))
        front = np.min(np.abs(t[:, None] - tt * np.arange(1, 4 * periods + 1, 2)[None, :]), axis=1) < 0.1 * tt
        results[friction] = err[~front].max()
    print(f"worst error against the exact line: unsteady {results['unsteady']:.4f}, steady {results['steady']:.4f}")
    assert results["unsteady"] < 0.03
    assert results["steady"] > 0.5


def blocked_both_ends(params, steps, bump=1e5):
    """A pressure bump at rest in the middle of a line closed at both ends. After every step:
    the discrete wave energy, (A dx / 2 beta) sum(p^2 + (Zc q)^2) with the end nodes
    half-weighted, and the energy the unsteady friction's terms hold: with ``z_k = Q - y_k/m_k``
    each term is a Maxwell element whose power ``Q F_k`` splits into ``(R/2) y_k^2/m_k >= 0``
    (dissipated) and the rate of ``(R/2) (r^2/nu) m_k/(2 n_k) z_k^2`` (stored); the zielke set's
    instantaneous tail adds the inertia ``(R/2) tail (r^2/nu) Q^2/2``."""
    line = Line(params)
    n = params.sections
    mid = slice(n // 3, 2 * n // 3)
    if line.unsteady:
        line.P[mid.start + 1:mid.stop + 1] = bump
    else:
        line.u[mid] = bump
        line.w[mid] = bump
    line.start(0.0)
    h = params.communication_step
    zc, dx = params.impedance, params.length / n
    scale = params.area * dx / (2 * params.bulk_modulus)
    weights = np.ones(n + 1)
    weights[[0, -1]] = 0.5
    ca, cb = line.c_a, line.c_b
    waves, stored = [], []
    for k in range(steps):
        line.p_a, line.q_a = ca, 0.0  # every node now at t_k: the ends from the inputs
        line.p_b, line.q_b = cb, 0.0
        if line.unsteady:
            p = np.concatenate([[line.p_a], line.P[1:-1], [line.p_b]])
            q = np.concatenate([[0.0], line.Q[1:-1], [0.0]])
        else:
            p = np.concatenate([[line.p_a], (line.u + line.w) / 2, [line.p_b]])
            q = np.concatenate([[0.0], (line.u - line.w) / (2 * line.B), [0.0]])
        waves.append(scale * np.sum(weights * (p**2 + (zc * q) ** 2)))
        memory = 0.0
        if line.unsteady:
            w = line.weights
            m, nk = np.array(w.m), np.array(w.n)
            r2_nu = (params.diameter / 2) ** 2 * params.density / params.viscosity
            z = q[:, None] - line.y[:, :len(m)] / m
            half_r = dx * params.resistance / 2
            memory = np.sum(weights[:, None] * half_r * r2_nu * m / (2 * nk) * z**2)
            memory += np.sum(weights * half_r * w.tail * r2_nu * q**2 / 2)
        stored.append(memory)
        published = (line.c_a, line.c_b)
        line.step(k * h, h)
        ca, cb = published
    return np.array(waves), np.array(stored)


def test_wave_energy_is_kept_without_friction_and_never_grows_with_it():
    # 1000 steps, 12 sections, 200 in. Without friction the wave energy stays constant to
    # round-off (1e-12 relative); with steady friction it never increases from one step to the
    # next. With unsteady friction the waves plus what the friction's terms hold never increase
    # (to 1e-13 of the start); the waves alone may, by up to 1e-4 of the start in a step (zielke;
    # 2e-10 trikha), when the friction's memory gives energy back: the test states it.
    e, _ = blocked_both_ends(LineParameters(length=200 * INCH, sections=12, friction="none"), 1000)
    assert np.max(np.abs(e / e[0] - 1)) < 1e-12
    e, _ = blocked_both_ends(LineParameters(length=200 * INCH, sections=12, friction="steady"), 1000)
    assert np.all(np.diff(e) <= 1e-13 * e[0]) and e[-1] < 0.9 * e[0]
    for weighting, wave_rise in (("zielke", 1e-4), ("trikha", 2e-10)):
        e, m = blocked_both_ends(LineParameters(length=200 * INCH, sections=12, friction="unsteady",
                                                weighting=weighting), 1000)
        total = e + m
        assert np.all(np.diff(total) <= 1e-13 * total[0]), weighting
        assert np.diff(e).max() <= wave_rise * e[0], weighting
        assert total[-1] == pytest.approx(total[0] / 3, rel=1e-6)  # at rest, the bump spread over the line


def test_unsteady_needs_two_sections_and_viscosity():
    from models import ParameterError

    with pytest.raises(ParameterError, match="at least 2 sections"):
        LineParameters(sections=1, friction="unsteady").check()
    with pytest.raises(ParameterError, match="viscosity"):
        LineParameters(viscosity=0.0, friction="unsteady").check()
    with pytest.raises(ParameterError, match="weighting"):
        LineParameters(friction="unsteady", weighting="vardy").check()


def test_line_fmu_with_unsteady_friction_against_the_exact_line(fmu_dir, write_scenario):
    # The same blocked 200-inch line through the Line FMU and the master (pressure source at a,
    # blocked end at b): within 3 % of the step of the exact line away from the fronts, as in
    # process, and the FMU equal to the same model in-process to 1e-9.
    from conftest import line_alone
    from orchestrator.core import runner

    text = line_alone("{type: PressureSource, parameters: {pressure: 1 MPa}}",
                      "{type: FlowSource, parameters: {flow: 0}}", length="200 in", sections=64,
                      stop_time="93 ms", friction="unsteady")
    system = runner.load(write_scenario(text), build=False)
    prepared, result = runner.simulate(system)
    _, inproc = runner.simulate(system, "in-process")
    scale = np.max(np.abs(inproc.data), axis=0)
    assert np.all(np.abs(result.data - inproc.data) <= 1e-9 * scale)
    line = LineParameters(length=200 * INCH, sections=64, friction="unsteady")
    tt = line.wave_travel_time
    t, far = result.time, result["end.port.p"] / 1e6
    te, ye = blocked_line_step(line, t[-1])
    front = np.min(np.abs(t[:, None] - tt * np.arange(1, 21, 2)[None, :]), axis=1) < 0.1 * tt
    assert t[-1] >= 20 * tt * 0.99
    assert np.max(np.abs(far - np.interp(t, te, ye))[~front]) < 0.03


@pytest.mark.parametrize("length,diameter,stop", [("10 in", "0.25 in", "0.3 s"), ("200 in", "0.25 in", "3 s"),
                                                   ("10 in", "1 in", "0.3 s")])
def test_pulse_test_of_the_line_fmu_alone(fmu_dir, write_scenario, length, diameter, stop):
    # The Line FMU alone, blocked at b, a pressure step at a (a step test: identification
    # differentiates it), 16 sections. Steady friction resonates at c0/(4L) within 1 %, but its
    # peak is 7-19 dB above the exact laminar line's; unsteady friction puts the resonance within
    # 0.1 % of the exact line's and its height within 1 dB of the exact one.
    # The issue asks for c0/(4L) within 1 % with unsteady friction too; that is not physics for
    # the thesis's oil in its 1/4-inch tube: the exact laminar line itself resonates 1.3 % (10 in)
    # and 5.8 % (200 in) below c0/(4L) (the frequency-dependent friction slows the wave), and a
    # model that resonated at c0/(4L) there would be wrong. Where the line is wide enough for the
    # exact line to lie within 1 % (1-inch tube: 0.3 %), the unsteady line's resonance does too.
    from conftest import line_alone
    from models.linear import blocked_line_response
    from orchestrator.analyses import system_identification as identification
    from orchestrator.core import runner

    inches, bore = float(length.split()[0]), float(diameter.split()[0])
    found = {}
    for friction in ("steady", "unsteady"):
        text = line_alone("{type: PressureSource, parameters: {pressure: 1 MPa}}",
                          "{type: FlowSource, parameters: {flow: 0}}", length=length, sections=16,
                          stop_time=stop, friction=friction, diameter=diameter)
        _, result = runner.simulate(runner.load(write_scenario(text, f"{friction}.yaml"), build=False))
        line = LineParameters(length=inches * INCH, diameter=bore * INCH, sections=16, friction=friction)
        f0 = line.wave_speed / (4 * line.length)
        grid = np.linspace(0.2 * f0, 1.8 * f0, 4001)
        response = identification.pulse_test(result.time, result["source.port.p"], result["end.port.p"], grid)
        first = min(response.resonances(), key=lambda r: abs(r.frequency_hz - f0))
        exact = np.abs(blocked_line_response(line, grid, "laminar"))
        height = float(np.interp(first.frequency_hz, response.frequency_hz, response.magnitude_db))
        found[friction] = (first.frequency_hz, height, grid[np.argmax(exact)], 20 * np.log10(exact.max()), f0)
        print(f"{length} x {diameter}, {friction}: resonance {first.frequency_hz:.2f} Hz (c0/4L {f0:.2f}, exact "
              f"{grid[np.argmax(exact)]:.2f}), peak {height:.2f} dB (exact {20 * np.log10(exact.max()):.2f})")
    f, height, f_exact, height_exact, f0 = found["steady"]
    assert f == pytest.approx(f0, rel=0.01) and height > height_exact + 5
    f, height, f_exact, height_exact, f0 = found["unsteady"]
    assert f == pytest.approx(f_exact, rel=1e-3) and abs(height - height_exact) < 1.0
    if bore >= 1:
        assert f == pytest.approx(f0, rel=0.01)
    else:
        assert f_exact < 0.99 * f0
