"""Linearised models of the servo system about its operating point (thesis eq 17, 31-49, 91-110).

Operating point: the valve at current ``i0`` drives the piston at steady speed against the
Coulomb friction, so the load pressure is ``P_L = F_c / A_p`` and each metering orifice drops
``(Ps - Pt - P_L)/2``. Linearising ``q = Cd w x_v sqrt(2 dp/rho)`` there gives

    K_i = Cd w K_x sqrt((Ps - Pt - P_L)/rho)                [m^3/(s A)]   flow gain per current
    K_c = Cd w x_v0 sqrt((Ps - Pt - P_L)/rho) / (2 (Ps - Pt - P_L))   [m^3/(s Pa)]  (eq 92)

for the load flow ``Q_L = K_i i - K_c P_L``; one port alone has ``dQ/dp = 2 K_c``. With a lap or
a null leakage (:mod:`models.valve.edges`) all four edges count at the symmetric operating point
(:func:`models.valve.edges.port_coefficients`; at null and ``P_L = 0``: ``K_i = 2 Cd w K_x
sqrt((Ps - Pt)/rho)`` and ``K_c = Cd w (u + x_l)/sqrt(rho (Ps - Pt))``, the open-centre valve of
Merritt 1967), so the damping at rest is no longer the critical centre's ``K_c = 0``.

**Lumped-mass lines** (eq 31, 91, 93, 98): the lines are only oil volume, added to the valve
port and chamber volumes (``V_t`` the total). Velocity over current is

    v/i = (K_i/A_p) / (s^2/w_h^2 + 2 zeta s/w_h + 1),
    w_h = sqrt(4 beta A_p^2 / (V_t M)),     zeta = (K_ce/A_p) sqrt(beta M / V_t),

with ``K_ce = K_c + C_i + C_e/2`` (the cylinder's leakage). Tables III-V come from these.

**Spool** (:mod:`models.valve.spool`): the thesis's eq 91-110 take the spool as a static gain
``x_v = K_x i``. A dynamic spool multiplies every response from current by its transfer function
``S(s)``, ``1/(tau s + 1)`` or ``w_n^2/(s^2 + 2 zeta w_n s + w_n^2)`` (unit steady gain;
:func:`models.valve.spool.spool_transfer`); ``w_h`` and ``zeta`` above stay those of the hydraulic mode,
and the resonance of ``S(s) v/i`` moves below it. A null bias ``i_0`` shifts the operating point:
the spool opening is ``K_x |i - i_0|``. The hysteresis (a play) is not linearised: about a point
its gain is 1 once the current moves one way, 0 while it reverses within the play.

**Lumped-parameter (distributed) lines** (eq 17): each line is a four-pole between its ends,
with one of three line models, ``"lossless"``, ``"laminar"`` or ``"lumped"``
(:mod:`models.line.transfer`, whose functions this module also offers).

With entrained air (:mod:`models.oil`) each valve port's and chamber's compliance ``V/beta``
takes ``beta_e`` at its side's operating pressure (:func:`compliances`), and the lumped-mass
model the whole volume's ``V_t / sum(V/beta)``.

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
from scipy import signal

from .cylinder.parameters import CylinderParameters
from .line.parameters import LineParameters
from .line.transfer import (LINE_MODELS, blocked_line_response, blocked_line_step, four_pole, inverse_laplace,
                            laminar_n, line_constants)
from .valve.edges import port_coefficients
from .oil import air_law
from .valve.spool import spool_transfer
from .valve.parameters import ServovalveParameters

__all__ = [  # the line's transfer functions are offered here too, where the analyses and tests look for them
    "LINE_MODELS", "LumpedMassModel", "OperatingPoint", "blocked_line_response", "blocked_line_step", "four_pole",
    "inverse_laplace", "laminar_n", "line_constants", "lumped_mass_model", "network_response", "operating_point",
    "side_volumes",
]


@dataclass(frozen=True)
class OperatingPoint:
    """Linearisation coefficients of valve and cylinder at a current (SI; eq 92).

    Parameters
    ----------
    current : float
        [A] the operating current less the null bias, its magnitude clipped to the rated current.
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
        [A] the operating current; the spool opens by ``K_x |current - null_bias|``, the
        magnitude clipped to the rated current.

    Returns
    -------
    OperatingPoint
        ``K_i``, ``K_c`` and ``K_ce`` there.

    Raises
    ------
    ValueError
        If the friction's load pressure takes all of the supply pressure drop.
    """
    i0 = min(abs(current - valve.null_bias), valve.rated_current)
    load = cylinder.coulomb_force / cylinder.area
    drop = valve.supply_pressure - valve.tank_pressure - load
    if drop <= 0:
        raise ValueError(f"the friction's load pressure {load:g} Pa takes all of the supply pressure drop; "
                         f"the piston cannot move")
    if valve.underlap or valve.null_leakage:  # the null region: all four edges (models.valve.edges)
        gain, conductance = port_coefficients(valve.edges(), valve.spool_gain * i0, valve.supply_pressure,
                                              valve.tank_pressure, load)
        ki, kc = gain * valve.spool_gain, conductance / 2
    else:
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
    spool : tuple or None, optional
        ``(numerator, denominator)`` of the spool's ``S(s)`` (:func:`models.valve.spool.spool_transfer`),
        ``None`` for a static spool.
    """

    steady_gain: float
    """[m/(s A)] ``K_i / A_p``: steady piston speed per current."""
    natural_frequency: float
    """[rad/s] ``w_h``."""
    damping_ratio: float
    """[-] ``zeta``."""
    total_volume: float
    """[m^3] ``V_t``."""
    spool: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    """``S(s)`` of a dynamic spool, in series with the hydraulic mode (``None``: static)."""

    @property
    def natural_frequency_hz(self) -> float:
        """[Hz] ``w_h / (2 pi)``."""
        return self.natural_frequency / (2 * math.pi)

    def velocity(self) -> signal.TransferFunction:
        """The piston velocity over the valve current.

        Returns
        -------
        scipy.signal.TransferFunction
            ``v(s)/i(s)`` [m/(s A)], eq 98, times the spool's ``S(s)`` if it is dynamic.
        """
        w, z = self.natural_frequency, self.damping_ratio
        return self._with_spool([self.steady_gain * w * w], [1.0, 2 * z * w, w * w])

    def position(self) -> signal.TransferFunction:
        """The piston position over the valve current.

        Returns
        -------
        scipy.signal.TransferFunction
            ``x(s)/i(s)`` [m/A], the velocity's over ``s``.
        """
        w, z = self.natural_frequency, self.damping_ratio
        return self._with_spool([self.steady_gain * w * w], [1.0, 2 * z * w, w * w, 0.0])

    def _with_spool(self, numerator: list, denominator: list) -> signal.TransferFunction:
        if self.spool is None:
            return signal.TransferFunction(numerator, denominator)
        return signal.TransferFunction(np.polymul(numerator, self.spool[0]), np.polymul(denominator, self.spool[1]))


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
    if air_law(valve) is not None or air_law(cylinder) is not None:  # beta_e of the whole volume
        lines = line_a.volume + line_b.volume
        beta = vt / (lines / beta + sum(compliances(valve, cylinder, op)))
    wh = math.sqrt(4 * beta * ap * ap / (vt * m))
    zeta = op.total_flow_pressure / ap * math.sqrt(beta * m / vt) + cylinder.viscous_friction / (2 * m * wh)
    return LumpedMassModel(op.flow_gain / ap, wh, zeta, vt, spool_transfer(valve))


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
        ``v(jw)/i(jw)`` [m/(s A)] at each frequency, times the spool's ``S(jw)`` if it is
        dynamic (module docstring).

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
    spool = spool_transfer(valve)
    if spool is None:
        return x[..., 4]
    return x[..., 4] * np.polyval(spool[0], s) / np.polyval(spool[1], s)


def compliances(valve: ServovalveParameters, cylinder: CylinderParameters,
                op: OperatingPoint) -> tuple[float, float, float, float]:
    """The compliances ``V/beta`` of the valve's ports and the chambers at the operating point.

    With entrained air (:mod:`models.oil`) ``beta`` is ``beta_e`` at each side's operating
    pressure, ``(Ps + Pt +- P_L)/2`` (side A +, side B -), the pressure the network is
    linearised about.

    Parameters
    ----------
    valve, cylinder
        The components' parameters.
    op : OperatingPoint
        The operating point (its load pressure).

    Returns
    -------
    tuple of float
        [m^3/Pa] valve port A, port B, chamber A, chamber B.
    """
    mean = (valve.supply_pressure + valve.tank_pressure) / 2
    sides = mean + op.load_pressure / 2, mean - op.load_pressure / 2

    def compliance(volume, params, p):
        law = air_law(params)
        return volume / (params.bulk_modulus if law is None else law(p))
    return (compliance(valve.port_volume_A, valve, sides[0]), compliance(valve.port_volume_B, valve, sides[1]),
            compliance(cylinder.chamber_volume_A, cylinder, sides[0]),
            compliance(cylinder.chamber_volume_B, cylinder, sides[1]))


def _network_equations(valve: ServovalveParameters, cylinder: CylinderParameters, op: OperatingPoint,
                       s: np.ndarray, ta: np.ndarray, tb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nine equations of :func:`network_response` at each ``s``, lines A and B as the
    four-poles ``ta`` and ``tb``: matrix and right-hand side for a unit current."""
    cpa, cpb, cca, ccb = compliances(valve, cylinder, op)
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
