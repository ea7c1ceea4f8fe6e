"""Linearised models of the servo system about its operating point (thesis eq 17, 31-49, 91-110).

Operating point: the valve at current ``i0`` drives the piston at steady speed against the
Coulomb friction, so the load pressure is ``P_L = F_c / A_p`` and each metering orifice drops
``(Ps - Pt - P_L)/2``. Linearising ``q = Cd w x_v sqrt(2 dp/rho)`` there gives

    K_i = Cd w K_x sqrt((Ps - Pt - P_L)/rho)                [m^3/(s A)]   flow gain per current
    K_c = Cd w x_v0 sqrt((Ps - Pt - P_L)/rho) / (2 (Ps - Pt - P_L))   [m^3/(s Pa)]  (eq 92)

for the load flow ``Q_L = K_i i - K_c P_L``; one port alone has ``dQ/dp = 2 K_c``.

**Lumped-mass lines** (eq 31, 91, 93, 98): the lines are only oil volume, added to the valve
port and chamber volumes (``V_t`` the total). Velocity over current is

    v/i = (K_i/A_p) / (s^2/w_h^2 + 2 zeta s/w_h + 1),
    w_h = sqrt(4 beta A_p^2 / (V_t M)),     zeta = (K_ce/A_p) sqrt(beta M / V_t),

with ``K_ce = K_c + C_i + C_e/2`` (the cylinder's leakage). Tables III-V come from these.

**Lumped-parameter (distributed) lines** (eq 17): each line is the four-pole

    [p2; Q2] = [[cosh(G L), -Zc sinh(G L)], [-sinh(G L)/Zc, cosh(G L)]] [p1; Q1]

between its ends, with ``G`` and ``Zc`` from one of three line models:

- ``"lossless"`` (eq 104-106): ``G = s/c0``, ``Zc = rho c0 / A``;
- ``"laminar"``: the exact laminar line (the "distributed friction" model the thesis names but
  does not use), ``G = (s/c0) sqrt(N)``, ``Zc = (rho c0/A) sqrt(N)``, ``N(s) = -J0(x)/J2(x)``,
  ``x = j r sqrt(s/nu)``. ``N -> 1`` at high frequency (lossless) and ``G Zc -> 128 mu/(pi D^4)``
  at zero frequency (Poiseuille);
- ``"lumped"``: ``[[1, 0], [-s C, 1]]``, only the line's capacitance ``C = A L/beta``.

The system (valve ports with their volumes, line A, chamber A, piston, chamber B, line B) is
solved as a linear network at each frequency; with ``"lumped"`` lines it is exactly the
rational model above. (The thesis's eq 103/110 is Watton's reduction of this network to one
line, without the port and chamber volumes; its program also computes the valve resistance
``Rv`` twice, the second time as ``Rl/(Kce*(Rl+1))``, which is not a resistance. The network
here keeps every volume.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal, special

from .cylinder import CylinderParameters
from .line import LineParameters
from .valve import ServovalveParameters

LINE_MODELS = ("lossless", "laminar", "lumped")


@dataclass(frozen=True)
class OperatingPoint:
    """Linearisation coefficients of valve and cylinder at a current (SI; eq 92).

    Parameters
    ----------
    current : float
        [A] the operating current, clipped to the rated current.
    load_pressure, flow_gain, flow_pressure, total_flow_pressure : float
        ``F_c/A_p`` [Pa], ``K_i`` [m^3/(s A)], ``K_c`` and ``K_ce`` [m^3/(s Pa)] (the fields'
        docstrings).
    """

    current: float
    load_pressure: float
    """[Pa] ``F_c / A_p``."""
    flow_gain: float
    """[m^3/(s A)] ``K_i``."""
    flow_pressure: float
    """[m^3/(s Pa)] ``K_c`` of the load flow."""
    total_flow_pressure: float
    """[m^3/(s Pa)] ``K_ce = K_c`` plus the cylinder's leakage."""


def operating_point(valve: ServovalveParameters, cylinder: CylinderParameters, current: float) -> OperatingPoint:
    """The operating point at a current (module docstring, eq 92).

    Parameters
    ----------
    valve : ServovalveParameters
        The servovalve.
    cylinder : CylinderParameters
        The cylinder, whose Coulomb friction sets the load pressure.
    current : float
        [A] the operating current (its magnitude, clipped to the rated current).

    Returns
    -------
    OperatingPoint
        ``K_i``, ``K_c`` and ``K_ce`` there.

    Raises
    ------
    ValueError
        If the friction's load pressure takes all of the supply pressure drop.
    """
    i0 = min(abs(current), valve.rated_current)
    load = cylinder.coulomb_force / cylinder.area
    drop = valve.supply_pressure - valve.tank_pressure - load
    if drop <= 0:
        raise ValueError(f"the friction's load pressure {load:g} Pa takes all of the supply pressure drop; "
                         f"the piston cannot move")
    kq = valve.discharge_coefficient * valve.orifice_width * math.sqrt(drop / valve.density)
    ki = kq * valve.spool_gain
    kc = kq * valve.spool_gain * i0 / (2 * drop)
    kce = kc + cylinder.internal_leakage + cylinder.external_leakage / 2
    return OperatingPoint(i0, load, ki, kc, kce)


@dataclass(frozen=True)
class LumpedMassModel:
    """The rational model of eq 98 with its characteristic figures (SI).

    Parameters
    ----------
    steady_gain : float
        [m/(s A)] ``K_i / A_p``.
    natural_frequency : float
        [rad/s] ``w_h`` (eq 93).
    damping_ratio : float
        [-] ``zeta``.
    total_volume : float
        [m^3] ``V_t``.
    """

    steady_gain: float
    """[m/(s A)] ``K_i / A_p``: steady piston speed per current."""
    natural_frequency: float
    """[rad/s] ``w_h``."""
    damping_ratio: float
    """[-] ``zeta``."""
    total_volume: float
    """[m^3] ``V_t``."""

    @property
    def natural_frequency_hz(self) -> float:
        """[Hz] ``w_h / (2 pi)``."""
        return self.natural_frequency / (2 * math.pi)

    def velocity(self) -> signal.TransferFunction:
        """The piston velocity over the valve current.

        Returns
        -------
        scipy.signal.TransferFunction
            ``v(s)/i(s)`` [m/(s A)], eq 98.
        """
        w, z = self.natural_frequency, self.damping_ratio
        return signal.TransferFunction([self.steady_gain * w * w], [1.0, 2 * z * w, w * w])

    def position(self) -> signal.TransferFunction:
        """The piston position over the valve current.

        Returns
        -------
        scipy.signal.TransferFunction
            ``x(s)/i(s)`` [m/A], the velocity's over ``s``.
        """
        w, z = self.natural_frequency, self.damping_ratio
        return signal.TransferFunction([self.steady_gain * w * w], [1.0, 2 * z * w, w * w, 0.0])


def side_volumes(valve: ServovalveParameters, line_a: LineParameters, line_b: LineParameters,
                 cylinder: CylinderParameters) -> tuple[float, float]:
    """The oil on each side of the piston.

    Parameters
    ----------
    valve : ServovalveParameters
        Its port volumes count.
    line_a, line_b : LineParameters
        The lines from valve port A to chamber A and from chamber B to valve port B.
    cylinder : CylinderParameters
        Its chamber volumes at mid-stroke count.

    Returns
    -------
    side_a, side_b : float
        [m^3] valve port, line and chamber volume of side A, and of side B.
    """
    return (valve.port_volume_A + line_a.volume + cylinder.chamber_volume_A,
            valve.port_volume_B + line_b.volume + cylinder.chamber_volume_B)


def lumped_mass_model(valve: ServovalveParameters, line_a: LineParameters, line_b: LineParameters,
                      cylinder: CylinderParameters, current: float) -> LumpedMassModel:
    """The lumped-mass model (eq 91, 93, 98) at a current.

    Parameters
    ----------
    valve, line_a, line_b, cylinder
        The components, as for :func:`side_volumes`; ``V_t`` is all the oil of both sides.
    current : float
        [A] the operating current.

    Returns
    -------
    LumpedMassModel
        Gain, natural frequency, damping ratio and volume.

    Raises
    ------
    ValueError
        If the piston cannot move at that current (:func:`operating_point`).
    """
    op = operating_point(valve, cylinder, current)
    vt = sum(side_volumes(valve, line_a, line_b, cylinder))
    beta, ap, m = cylinder.bulk_modulus, cylinder.area, cylinder.mass
    wh = math.sqrt(4 * beta * ap * ap / (vt * m))
    zeta = op.total_flow_pressure / ap * math.sqrt(beta * m / vt) + cylinder.viscous_friction / (2 * m * wh)
    return LumpedMassModel(op.flow_gain / ap, wh, zeta, vt)


def line_constants(line: LineParameters, s: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """The line's propagation operator and characteristic impedance.

    Parameters
    ----------
    line : LineParameters
        The line.
    s : array_like
        [1/s] Laplace variable(s).
    model : str
        ``"lossless"`` or ``"laminar"`` (module docstring).

    Returns
    -------
    G, Zc : numpy.ndarray
        ``G(s)`` [1/m] and ``Zc(s)`` [Pa s/m^3].

    Raises
    ------
    ValueError
        For another model (``"lumped"`` has no propagation constant).
    """
    s = np.asarray(s, dtype=complex)
    z0 = line.density * line.wave_speed / line.area
    if model == "lossless":
        return s / line.wave_speed, np.full_like(s, z0)
    if model == "laminar":
        n = laminar_n(s, line.diameter / 2, line.viscosity / line.density)
        root = np.sqrt(n)
        return s / line.wave_speed * root, z0 * root
    raise ValueError(f"line model {model!r} has no propagation constant (models: lossless, laminar)")


def laminar_n(s: np.ndarray, radius: float, nu: float) -> np.ndarray:
    """The laminar line's frequency-dependent factor ``N(s) = -J0(x)/J2(x)``, ``x = j r sqrt(s/nu)``.

    ``N -> 1`` at high frequency, ``8 nu/(r^2 s)`` at low. Exponentially scaled Bessel functions
    keep the ratio finite at high frequency.

    Parameters
    ----------
    s : array_like
        [1/s] Laplace variable(s).
    radius : float
        [m] the tube's inner radius ``r``.
    nu : float
        [m^2/s] kinematic viscosity (0: ``N = 1``, lossless).

    Returns
    -------
    numpy.ndarray
        ``N(s)``, complex.
    """
    s = np.asarray(s, dtype=complex)
    if nu == 0:
        return np.ones_like(s)
    x = 1j * radius * np.sqrt(s / nu)
    return -special.jve(0, x) / special.jve(2, x)


def four_pole(line: LineParameters, s: np.ndarray, model: str) -> np.ndarray:
    """The line's transfer matrix (eq 17) from end a to end b, flow positive from a towards b.

    Parameters
    ----------
    line : LineParameters
        The line, of length ``L``.
    s : array_like
        [1/s] Laplace variable(s), e.g. ``j w``.
    model : str
        One of :data:`LINE_MODELS`.

    Returns
    -------
    numpy.ndarray
        Shape ``s.shape + (2, 2)``: ``[p_b; Q_b] = T [p_a; Q_a]``.
    """
    s = np.asarray(s, dtype=complex)
    t = np.empty(s.shape + (2, 2), dtype=complex)
    if model == "lumped":
        t[..., 0, 0] = 1.0
        t[..., 0, 1] = 0.0
        t[..., 1, 0] = -s * line.volume / line.bulk_modulus
        t[..., 1, 1] = 1.0
        return t
    g, zc = line_constants(line, s, model)
    gl = g * line.length
    ch, sh = np.cosh(gl), np.sinh(gl)
    t[..., 0, 0] = ch
    t[..., 0, 1] = -zc * sh
    t[..., 1, 0] = -sh / zc
    t[..., 1, 1] = ch
    return t


def network_response(valve: ServovalveParameters, line_a: LineParameters, line_b: LineParameters,
                     cylinder: CylinderParameters, current: float, frequency_hz: np.ndarray,
                     model: str = "laminar") -> np.ndarray:
    """The frequency response of the whole linearised network with four-pole lines.

    Unknowns per frequency: valve-port pressures and line flows on both sides, chamber
    pressures, piston velocity; nine linear equations (valve ports, two lines, two chambers,
    the piston), solved for a unit current.

    Parameters
    ----------
    valve, line_a, line_b, cylinder
        The components, as for :func:`side_volumes`.
    current : float
        [A] the operating current.
    frequency_hz : array_like
        [Hz] the frequencies.
    model : str, optional
        The lines' model, one of :data:`LINE_MODELS` (default ``"laminar"``).

    Returns
    -------
    numpy.ndarray
        ``v(jw)/i(jw)`` [m/(s A)] at each frequency.

    Raises
    ------
    ValueError
        For an unknown model, or a current at which the piston cannot move.
    """
    if model not in LINE_MODELS:
        raise ValueError(f"unknown line model {model!r} (models: {', '.join(LINE_MODELS)})")
    op = operating_point(valve, cylinder, current)
    f = np.asarray(frequency_hz, dtype=float)
    s = 2j * math.pi * f
    ta, tb = four_pole(line_a, s, model), four_pole(line_b, s, model)
    a, rhs = _network_equations(valve, cylinder, op, s, ta, tb)
    x = np.linalg.solve(a, rhs[..., None])[..., 0]
    return x[..., 4]


def _network_equations(valve: ServovalveParameters, cylinder: CylinderParameters, op: OperatingPoint,
                       s: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nine equations of :func:`network_response` at each ``s``, lines A and B as the
    four-poles ``ta`` and ``tb``: matrix and right-hand side for a unit current."""
    beta = cylinder.bulk_modulus
    cpa, cpb = valve.port_volume_A / valve.bulk_modulus, valve.port_volume_B / valve.bulk_modulus
    cca, ccb = cylinder.chamber_volume_A / beta, cylinder.chamber_volume_B / beta
    kc_port = 2 * op.flow_pressure
    ki, ap, m, b = op.flow_gain, cylinder.area, cylinder.mass, cylinder.viscous_friction
    ci, ce = cylinder.internal_leakage, cylinder.external_leakage
    # unknowns: 0 pvA, 1 QA1 (into line A at the valve), 2 pcA, 3 QA2 (out of line A into chamber A),
    #           4 v, 5 pcB, 6 QB1 (into line B at the cylinder), 7 pvB, 8 QB2 (out of line B into the valve)
    a = np.zeros(s.shape + (9, 9), dtype=complex)
    rhs = np.zeros(s.shape + (9,), dtype=complex)
    a[..., 0, 0] = s * cpa + kc_port              # Ki i - 2Kc pvA = s CpA pvA + QA1
    a[..., 0, 1] = 1.0
    rhs[..., 0] = ki
    a[..., 1, 2] = -1.0                           # pcA = T11 pvA + T12 QA1
    a[..., 1, 0] = ta[..., 0, 0]
    a[..., 1, 1] = ta[..., 0, 1]
    a[..., 2, 3] = -1.0                           # QA2 = T21 pvA + T22 QA1
    a[..., 2, 0] = ta[..., 1, 0]
    a[..., 2, 1] = ta[..., 1, 1]
    a[..., 3, 3] = 1.0                            # QA2 = s CcA pcA + Ap v + Ci (pcA - pcB) + Ce pcA
    a[..., 3, 2] = -(s * cca + ci + ce)
    a[..., 3, 4] = -ap
    a[..., 3, 5] = ci
    a[..., 4, 4] = m * s + b                      # (M s + b) v = Ap (pcA - pcB)
    a[..., 4, 2] = -ap
    a[..., 4, 5] = ap
    a[..., 5, 4] = ap                             # Ap v + Ci (pcA - pcB) - Ce pcB = s CcB pcB + QB1
    a[..., 5, 2] = ci
    a[..., 5, 5] = -(ci + ce + s * ccb)
    a[..., 5, 6] = -1.0
    a[..., 6, 7] = -1.0                           # pvB = T11 pcB + T12 QB1
    a[..., 6, 5] = tb[..., 0, 0]
    a[..., 6, 6] = tb[..., 0, 1]
    a[..., 7, 8] = -1.0                           # QB2 = T21 pcB + T22 QB1
    a[..., 7, 5] = tb[..., 1, 0]
    a[..., 7, 6] = tb[..., 1, 1]
    a[..., 8, 8] = 1.0                            # QB2 = s CpB pvB + Ki i + 2Kc pvB
    a[..., 8, 7] = -(s * cpb + kc_port)
    rhs[..., 8] = ki
    return a, rhs


def blocked_line_response(line: LineParameters, frequency_hz: np.ndarray, model: str = "laminar") -> np.ndarray:
    """The response of a line driven in pressure at end a with end b blocked.

    Parameters
    ----------
    line : LineParameters
        The line.
    frequency_hz : array_like
        [Hz] the frequencies.
    model : str, optional
        One of :data:`LINE_MODELS` (default ``"laminar"``).

    Returns
    -------
    numpy.ndarray
        ``p_b/p_a = 1/T11``; its resonances sit at ``(2k - 1) c0 / (4 L)``.
    """
    s = 2j * math.pi * np.asarray(frequency_hz, dtype=float)
    return 1.0 / four_pole(line, s, model)[..., 0, 0]


def inverse_laplace(transform, t_end: float, samples: int = 2**16, decay: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """``f(t)`` on ``[0, 4 t_end)`` from its Laplace transform ``transform(s)`` (vectorised), by
    the FFT along ``s = sigma + j w`` (a damping shift): ``f(t) = e^(sigma t)/(2 pi) int F(sigma
    + j w) e^(j w t) dw`` on a grid of ``samples`` points over ``T = 4 t_end``, with ``sigma =
    decay / T`` so that the wrap-around of later times is damped by ``e^-decay`` (4.5e-5) and
    Lanczos sigma factors against Gibbs' overshoot at jumps. Only ``t <= t_end`` is accurate
    (``e^(sigma t)`` amplifies the wrap-around towards the end of the grid).

    Parameters
    ----------
    transform : callable
        ``F(s)``, vectorised over complex ``s``.
    t_end : float
        The last time wanted (in the unit of ``1/s``).
    samples : int, optional
        Grid points over ``4 t_end`` (default ``2**16``).
    decay : float, optional
        ``sigma T`` (default 10).

    Returns
    -------
    t, f : numpy.ndarray
        The grid over ``[0, 4 t_end)`` and ``f(t)`` on it.
    """
    period = 4.0 * t_end
    sigma = decay / period
    k = np.arange(samples // 2 + 1)
    s = sigma + 2j * math.pi * k / period
    spectrum = transform(s) * np.sinc(k / (samples // 2 + 1))
    t = np.arange(samples) * period / samples
    return t, np.fft.irfft(spectrum, n=samples) * samples / period * np.exp(sigma * t)


def blocked_line_step(line: LineParameters, t_end: float, model: str = "laminar",
                      samples: int = 2**18) -> tuple[np.ndarray, np.ndarray]:
    """Far-end pressure of a line blocked at end b after a unit pressure step at end a at ``t = 0``.

    Parameters
    ----------
    line : LineParameters
        The line.
    t_end : float
        [s] the last time wanted.
    model : str, optional
        One of :data:`LINE_MODELS` (default ``"laminar"``).
    samples : int, optional
        Grid points of :func:`inverse_laplace` (default ``2**18``).

    Returns
    -------
    t, p : numpy.ndarray
        [s] and [-]: the inverse transform of ``1/(s T11(s))``, for ``t <= t_end``.
    """
    t, p = inverse_laplace(lambda s: 1.0 / (s * four_pole(line, s, model)[..., 0, 0]), t_end, samples)
    keep = t <= t_end
    return t[keep], p[keep]

