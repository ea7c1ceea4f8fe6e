"""The oil's effective bulk modulus with entrained (undissolved) air.

Free air in the oil makes it far softer at low pressure than the liquid's bulk modulus says:
with 1 % of air by volume at atmospheric pressure (n = 1.4, the thesis's ``beta_L`` = 1.03 GPa) a
volume has half the liquid's stiffness at 1.23 MPa absolute and 1.4 % of it at atmospheric, which
lowers a servo's hydraulic resonance at low pressure and softens the pulse test's low-pressure
half-waves.

The mixture (Manring, *Hydraulic Control Systems*, Wiley 2005, sec. 2.3; the same law as
Simscape's Constant Volume Hydraulic Chamber and Hydraulic Fluid blocks): liquid of bulk modulus
``beta_L`` with free air of volume ``V_g = alpha V_L (p_a/p)^(1/n)`` at the absolute pressure
``p`` (polytropic, ``p V_g^n`` constant; ``alpha`` the air's volume per liquid volume at the
atmospheric pressure ``p_a``, the liquid's own change of volume neglected in the ratio). Then

    1/beta_e = -(1/V) dV/dp = (V_L/beta_L + V_g/(n p)) / (V_L + V_g),   V = V_L + V_g,

    beta_e(p) = beta_L (1 + x) / (1 + x beta_L / (n p)),      x = alpha (p_a/p)^(1/n).

With ``alpha = 0`` it is ``beta_L``; the components then keep their constant modulus on their
own code path (:func:`air_law` gives ``None``), so their results are exactly those without this
module. ``beta_e <= beta_L`` wherever ``n p <= beta_L`` (up to about 1 GPa for oil), so the
liquid's modulus still bounds how stiff a volume can be (the components' substep counts).

The pressures of the ports and scenarios are gauge; ``p = p_gauge + p_a``. The law is not
defined at or below absolute zero: the pressure there is taken as :data:`MINIMUM_PRESSURE`
(where ``beta_e`` is about ``n`` Pa, so a volume that reaches it hardly resists expansion).
A pressure that low is below the oil's vapour pressure, which a cavitation model bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import cython
from cython.cimports.libc.math import pow

from .parameters import NONNEGATIVE, POSITIVE, Rule, param

MINIMUM_PRESSURE = 1.0
_MINIMUM = MINIMUM_PRESSURE  # the same, a C double compiled (oil.pxd)
"""[Pa] absolute: the pressure the law is evaluated at for any lower one."""

POLYTROPIC_EXPONENT = 1.4
"""The default ``n``: adiabatic compression of air, as in the fast transients of a servo
(1.0 is isothermal, for slow processes)."""


def air_fraction_param() -> Any:
    """The ``air_fraction`` field of a component with lumped oil volumes (default 0: no air)."""
    return param(0.0, "1", "entrained (undissolved) air per unit volume of liquid at atmospheric_pressure, "
                 "alpha (0: none; 0.01 is 1 %)", _AIR_FRACTION)


def polytropic_exponent_param() -> Any:
    """The ``polytropic_exponent`` field: how the entrained air compresses."""
    return param(POLYTROPIC_EXPONENT, "1", "polytropic exponent n of the entrained air (1: isothermal, "
                 "1.4: adiabatic)", _EXPONENT)


_AIR_FRACTION = Rule(lambda v: NONNEGATIVE(v) and v <= 1.0, "must be from 0 to 1", 0.0, 1.0)
_EXPONENT = Rule(lambda v: POSITIVE(v) and 1.0 <= v <= 2.0, "must be from 1 to 2", 1.0, 2.0)


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def effective_bulk_modulus(p: cython.double, liquid: cython.double, air_fraction: cython.double,
                           exponent: cython.double, atmospheric: cython.double) -> cython.double:
    """The bulk modulus of oil with entrained air at a gauge pressure (module docstring).

    Parameters
    ----------
    p : float
        [Pa] gauge pressure.
    liquid : float
        [Pa] the liquid's bulk modulus ``beta_L``.
    air_fraction : float
        ``alpha``: free air per unit volume of liquid at ``atmospheric``.
    exponent : float
        The air's polytropic exponent ``n``.
    atmospheric : float
        [Pa] the absolute pressure of gauge zero, ``p_a``.

    Returns
    -------
    float
        [Pa] ``beta_L (1 + x) / (1 + x beta_L / (n p_abs))``, ``x = alpha (p_a/p_abs)^(1/n)``,
        ``p_abs = max(p + p_a, MINIMUM_PRESSURE)``.
    """
    p_abs: cython.double = p + atmospheric
    if _MINIMUM > p_abs:  # max(p + atmospheric, MINIMUM_PRESSURE)
        p_abs = _MINIMUM
    x: cython.double = air_fraction * pow(atmospheric / p_abs, 1.0 / exponent)
    return liquid * (1.0 + x) / (1.0 + x * liquid / (exponent * p_abs))


@dataclass(frozen=True)
class EntrainedAir:
    """The law ``p -> beta_e(p)`` of one oil: a callable over plain numbers (for the hot path).

    Parameters
    ----------
    liquid : float
        [Pa] ``beta_L``.
    air_fraction : float
        ``alpha`` (> 0).
    exponent : float
        ``n``.
    atmospheric : float
        [Pa] ``p_a``.
    """

    liquid: float
    air_fraction: float
    exponent: float
    atmospheric: float

    def __call__(self, p: float) -> float:
        """[Pa] :func:`effective_bulk_modulus` at the gauge pressure ``p`` [Pa]."""
        return effective_bulk_modulus(p, self.liquid, self.air_fraction, self.exponent, self.atmospheric)


def air_law(params: Any) -> Callable[[float], float] | None:
    """The bulk modulus law of a component's oil, or ``None`` without entrained air.

    Parameters
    ----------
    params : Parameters
        With ``bulk_modulus``, ``air_fraction``, ``polytropic_exponent`` and
        ``atmospheric_pressure``.

    Returns
    -------
    EntrainedAir or None
        ``None`` for ``air_fraction = 0``: the component keeps its constant ``bulk_modulus``.
    """
    if params.air_fraction == 0.0:
        return None
    return EntrainedAir(params.bulk_modulus, params.air_fraction, params.polytropic_exponent,
                        params.atmospheric_pressure)
