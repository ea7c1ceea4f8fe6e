"""Linearised models against the thesis's Tables III-V and analytic limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import CylinderParameters, LineParameters, ServovalveParameters
from models.constants import INCH
from models.linear import (blocked_line_response, laminar_n, line_constants, lumped_mass_model, network_response,
                           operating_point)

VALVE, CYLINDER = ServovalveParameters(), CylinderParameters()
# Tables III-V. Table IV prints 0.2307 at 15 mA and 10 inches, a transposition of 0.2037: the
# damping is linear in the current (K_c is), 0.0679 * 3 = 0.2037.
TABLES = {
    10: (109.94, [0.0679, 0.1358, 0.2037, 0.2716]),
    100: (69.85, [0.0431, 0.0863, 0.1294, 0.1725]),
}


@pytest.mark.parametrize("length_in", [10, 100])
@pytest.mark.parametrize("k, current_ma", list(enumerate([5, 10, 15, 20])))
def test_linear_theory_gives_tables_iii_to_v(length_in, k, current_ma):
    """Within 0.1 %: steady speed 0.8272 in/s per 5 mA, natural frequency, damping."""
    line = LineParameters(length=length_in * INCH)
    model = lumped_mass_model(VALVE, line, line, CYLINDER, current_ma * 1e-3)
    frequency, damping = TABLES[length_in]
    assert model.steady_gain * current_ma * 1e-3 / INCH == pytest.approx(0.8272 * current_ma / 5, rel=1e-3)
    assert model.natural_frequency_hz == pytest.approx(frequency, rel=1e-3)
    assert model.damping_ratio == pytest.approx(damping[k], rel=1e-3)


def test_network_with_lumped_lines_is_the_rational_model():
    f = np.logspace(-1, 3.5, 300)
    line = LineParameters(length=100 * INCH)
    model = lumped_mass_model(VALVE, line, line, CYLINDER, 7e-3)
    _, exact = model.velocity().freqresp(2 * np.pi * f)
    network = network_response(VALVE, line, line, CYLINDER, 7e-3, f, "lumped")
    np.testing.assert_allclose(network, exact, rtol=1e-10)


@pytest.mark.parametrize("model", ["lossless", "laminar"])
def test_distributed_network_has_the_steady_gain_at_low_frequency(model):
    """At zero frequency the flow passes the lines' Poiseuille resistance R L (none if lossless):
    v/i = (K_i/A_p) / (1 + 2 K_c R L), 2 % below K_i/A_p for 200-inch lines at 10 mA."""
    line = LineParameters(length=200 * INCH)
    g0 = network_response(VALVE, line, line, CYLINDER, 10e-3, np.array([1e-4]), model)[0]
    op = operating_point(VALVE, CYLINDER, 10e-3)
    resistance = line.resistance * line.length if model == "laminar" else 0.0
    assert abs(g0) == pytest.approx(op.flow_gain / CYLINDER.area / (1 + 2 * op.flow_pressure * resistance), rel=1e-4)


def test_laminar_line_tends_to_lossless_as_viscosity_vanishes():
    f = np.logspace(0, 4, 50)
    s = 2j * np.pi * f
    lossless = line_constants(LineParameters(), s, "lossless")
    for mu in (1e-6, 1e-9):
        g, zc = line_constants(LineParameters(viscosity=mu), s, "laminar")
        np.testing.assert_allclose(g, lossless[0], rtol=50 * math.sqrt(mu))
        np.testing.assert_allclose(zc, lossless[1], rtol=50 * math.sqrt(mu))


def test_laminar_line_has_the_poiseuille_resistance_at_zero_frequency():
    """Series impedance G*Zc -> R = 128 mu/(pi D^4) and shunt admittance G/Zc -> s A/beta."""
    line = LineParameters()
    s = np.array([2j * np.pi * 1e-4])
    g, zc = line_constants(line, s, "laminar")
    assert (g * zc)[0].real == pytest.approx(line.resistance, rel=1e-4)
    assert (g / zc)[0] == pytest.approx(s[0] * line.area / line.bulk_modulus, rel=1e-6)
    assert laminar_n(s, line.diameter / 2, line.viscosity / line.density)[0] == pytest.approx(
        8 * line.viscosity / line.density / ((line.diameter / 2) ** 2 * s[0]), rel=1e-3)


def _blocked_peaks(line, model, k_max=4):
    quarter = line.wave_speed / (4 * line.length)
    peaks = []
    for k in range(1, k_max + 1):
        expected = (2 * k - 1) * quarter
        f = np.linspace(expected * 0.85, expected * 1.05, 40001)
        peaks.append((f[np.argmax(np.abs(blocked_line_response(line, f, model)))], expected))
    return peaks


def test_blocked_line_resonances_sit_at_odd_quarter_waves():
    """Pressure-driven line, far end blocked: the lossless line resonates at (2k-1) c0/(4L)
    (k = 1..4, to the 1e-5 grid); the laminar line's friction lowers its phase speed, so its
    resonances lie below them, by 5.8 / 3.3 / 2.6 / 2.2 % for the thesis's oil in a 200-inch
    line, shrinking with frequency and as sqrt(viscosity) (100x less viscous: 10x closer)."""
    line = LineParameters(length=200 * INCH)
    for peak, expected in _blocked_peaks(line, "lossless"):
        assert peak == pytest.approx(expected, rel=1e-5)
    shifts = [1 - peak / expected for peak, expected in _blocked_peaks(line, "laminar")]
    assert all(0 < s < 0.06 for s in shifts) and shifts == sorted(shifts, reverse=True)
    thin = [1 - peak / expected for peak, expected in _blocked_peaks(line.replace(viscosity=line.viscosity / 100),
                                                                       "laminar")]
    for s, t in zip(shifts, thin):
        assert s / t == pytest.approx(10, rel=0.1)
