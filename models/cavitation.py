"""Vapour cavities: the bookkeeping shared by a line's MOC nodes, a Q-type port and a lumped volume.

Where ``cavitation`` is on, no pressure falls below the vapour pressure: where the liquid alone
would go below it, the pressure is held at it and a cavity of vapour opens, which grows and
shrinks by the difference of the flows out of and into its node and collapses when its volume
would become negative (the discrete vapour cavity model, DVCM: Wylie & Streeter, *Fluid
Transients in Systems*, Prentice Hall 1993, ch. 8; Bergant, Simpson & Tijsseling, "Water hammer
with column separation: a historical review", J. Fluids Struct. 22 (2006) 135-171; their
cavity volume integrates the flow difference with a weighting ``psi`` between the new and the
old value, here ``psi = 1``, below).

Pressures: the ports and scenarios use gauge pressures; ``vapour_pressure`` is ABSOLUTE and
``atmospheric_pressure`` converts it, so a cavity holds the gauge pressure

    p_v = vapour_pressure - atmospheric_pressure          (default 3 kPa - 101.325 kPa).

Every output stays gauge.

The default ``vapour_pressure`` is 3 kPa absolute, the "cavitation pressure" an engineer takes
for a mineral oil, not the vapour pressure of its hydrocarbons, which is far lower (pascals at
room temperature; Totten (ed.), *Handbook of Hydraulic Fluid Technology*, Marcel Dekker 2000):
oil from a tank at atmospheric pressure holds up to about 10 % air by volume in solution, and a
cavity that a transient opens fills with vapour and with what air comes out of solution in it,
which in a transient of milliseconds is little, gas release being far slower than vaporisation
(Wylie & Streeter 1993, ch. 8, on gas release; Bergant et al. 2006 leave gaseous cavitation out
for the same reason). A few kPa absolute is what such a cavity holds; it is a judgement, not a
measured property of one oil. Air release itself, its dynamics and the bubbles' effect on the
wave speed are not modelled (README, Limits). A run depends on the value only through ``p_v``:
3 kPa instead of 0 or 10 kPa moves the pressure difference that decelerates a liquid column
from a reservoir at 1 atm by 3 to 7 %.

**A cavity at a node.** Over one step a node (an interior MOC node, a Q-type port, a lumped
volume) has a compliance ``C`` [m^3/Pa]: its pressure falls by ``dV/C`` when a cavity of
``dV`` opens, the liquid around it unchanged. If ``p_free`` is the pressure the node takes from
the liquid alone (the MOC's ``(CP + CM)/2``, a port's ``c - Zc q``) and ``V`` the cavity's volume
at the start of the step, the liquid state ``s = p_free - V/C`` (:func:`liquid_state`) gives

    p = max(s, p_v),        V' = C max(p_v - s, 0)                     (:func:`vapour_cavity`):

held at ``p_v`` while the cavity lasts (``V' = V + C (p_v - p_free) > 0``, the growth by the flow
difference over the step), and otherwise the liquid pressure ``p = s = p_free - V/C >= p_v``, in
which the step's flows close the rest ``V`` of the cavity exactly (``V' = 0``, the collapse). So
the cavity volume is the implicit (``psi = 1``) integral of the flow difference, the liquid and
the cavity together conserve mass exactly, and a node that never reaches ``p_v`` computes what it
computes without cavitation (``s = p_free - 0/C = p_free``). The usual DVCM instead sets a
negative volume to zero and takes the pressure from the liquid alone, which loses up to ``C
(p_free - p_v)`` of liquid at each collapse (on the closure of tests/test_cavitation.py, 3.7e-4
of the line's content in 0.68 s, measured); here the collapse
step includes the cavity's last volume (the pressure spike ``p_free - V/C`` is lower by it).

- MOC interior node (:mod:`models.line.cavitation`): ``C = 2 h/B``, from ``P + B Qu = CP`` and
  ``P - B Qd = CM``, the two flows being the upstream and the downstream one.
- Q-type port imposing a flow ``q`` (:class:`PortCavity`, the flow source; a valve port without
  volume): ``p = c - Zc q``, so ``C = h/Zc``, and the port takes ``q = (c - p)/Zc`` from the wave.
- Lumped volume ``V`` with a pressure state (for valve ports, chambers, ``Volume``): integrate the
  state ``s`` as the pressure, ``ds/dt = (beta/V) (inflow - outflow)``, and read ``p = max(s, p_v)``
  and the cavity volume ``(V/beta) max(p_v - s, 0)``: :func:`vapour_cavity` with ``C = V/beta``.
  The liquid's content ``(V/beta) p`` less the cavity is ``(V/beta) s`` whether or not there is a
  cavity, so mass is exactly what ``s`` integrates. (In a chamber whose volume changes, ``ds/dt =
  (beta/V) (q - dV/dt)`` as its pressure equation has it, the cavity ``(V/beta) (p_v - s)`` grows
  by ``dV/dt - q`` to first order in ``p/beta``, the order of that equation.)
"""

from __future__ import annotations


import cython
import numpy as np
from cython.cimports.libc.math import expm1

from . import constants as k
from .parameters import NONNEGATIVE, POSITIVE, Problem, one_of, param

if not cython.compiled:  # compiled: cimported (cavitation.pxd)
    from .waves import port_flow, port_pressure

CAVITATION_MODELS = ("none", "dvcm")
"""The values of every component's ``cavitation``: ``"none"`` (pressures unbounded, the thesis's
models) and ``"dvcm"`` (a discrete vapour cavity wherever the pressure would fall below ``p_v``)."""


def cavitation_param(where: str):
    """Declare a component's ``cavitation`` parameter (``'none'`` by default).

    Parameters
    ----------
    where : str
        Where the cavities are, for the description (``"at every interior MOC node"``).

    Returns
    -------
    dataclasses.Field
        A :func:`~models.parameters.param` field, one of :data:`CAVITATION_MODELS`.
    """
    return param("none", "", f"vapour cavities: 'none' (no bound on the pressure) or 'dvcm' (discrete vapour "
                             f"cavity {where}: no pressure below vapour_pressure, the cavity grows and collapses "
                             f"with mass conserved)", one_of(*CAVITATION_MODELS))


def vapour_pressure_param():
    """Declare ``vapour_pressure`` [Pa, absolute] (default :data:`models.constants.VAPOUR_PRESSURE`).

    Returns
    -------
    dataclasses.Field
    """
    return param(k.VAPOUR_PRESSURE, "Pa", "ABSOLUTE pressure a vapour cavity holds, with cavitation on (a "
                                          "mineral oil's cavitation pressure, 3 kPa abs; the cavity's gauge "
                                          "pressure is vapour_pressure - atmospheric_pressure)", NONNEGATIVE)


def atmospheric_pressure_param():
    """Declare ``atmospheric_pressure`` [Pa, absolute] (default 101325 Pa).

    Returns
    -------
    dataclasses.Field
    """
    return param(k.ATMOSPHERIC_PRESSURE, "Pa", "ABSOLUTE pressure of the atmosphere, gauge zero: converts the "
                                               "gauge pressures of the ports for the absolute vapour_pressure and "
                                               "the entrained air", POSITIVE)


def vapour_pressure_gauge(vapour_pressure: float, atmospheric_pressure: float) -> float:
    """The gauge pressure a cavity holds.

    Parameters
    ----------
    vapour_pressure, atmospheric_pressure : float
        [Pa] both absolute.

    Returns
    -------
    float
        [Pa] gauge, ``vapour_pressure - atmospheric_pressure``.
    """
    return float(vapour_pressure) - float(atmospheric_pressure)


def cavity_pressure(params) -> float | None:
    """The gauge pressure a component's cavities hold, or ``None`` with cavitation off.

    Parameters
    ----------
    params : Parameters
        With ``cavitation``, ``vapour_pressure`` and ``atmospheric_pressure``.

    Returns
    -------
    float or None
        [Pa] :func:`vapour_pressure_gauge` of the parameters; ``None`` for ``cavitation: none``.
    """
    if params.cavitation == "none":
        return None
    return vapour_pressure_gauge(params.vapour_pressure, params.atmospheric_pressure)


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def lumped_cavity(volume: cython.double, s: cython.double, p_v: cython.double,
                  stiffness: cython.double) -> cython.double:
    """The cavity of a lumped volume whose liquid state ``s`` is below ``p_v``.

    ``V (1 - exp(-max(p_v - s, 0)/beta))``, to first order :func:`vapour_cavity`'s
    ``(V/beta) (p_v - s)``. This form keeps a blocked volume's mass ``rho(p) (V - V_cav)``
    exact, as its pressure equation ``dp/dt = beta/V (q - dV/dt)`` conserves ``V exp(p/beta)``.

    Parameters
    ----------
    volume : float
        [m^3] the volume ``V`` (a chamber's at its piston position).
    s : float
        [Pa] its liquid state.
    p_v : float
        [Pa] gauge cavity pressure.
    stiffness : float
        [Pa] the oil's bulk modulus at ``p_v`` (``beta_e(p_v)`` with entrained air).

    Returns
    -------
    float
        [m^3] the cavity's volume, 0 where ``s >= p_v``.
    """
    below: cython.double = s - p_v
    if 0.0 < below:  # min(s - p_v, 0.0)
        below = 0.0
    return -volume * expm1(below / stiffness)


def below_vapour(params, name: str, value: float) -> list[Problem]:
    """A problem if a pressure the component starts with is below the cavity pressure.

    Parameters
    ----------
    params : Parameters
        With ``cavitation``, ``vapour_pressure`` and ``atmospheric_pressure``.
    name : str
        The parameter that sets the pressure (``"initial_pressure"``).
    value : float
        [Pa] gauge, the lowest pressure it gives.

    Returns
    -------
    list of Problem
        Empty if cavitation is off or ``value`` is at least ``p_v``.
    """
    p_v = vapour_pressure_gauge(params.vapour_pressure, params.atmospheric_pressure)
    if params.cavitation == "none" or value >= p_v:
        return []
    return [Problem(name, value, "Pa", f"gives a pressure of {value:.6g} Pa gauge at the start, below the vapour "
                                      f"pressure {p_v:.6g} Pa gauge (vapour_pressure - atmospheric_pressure); raise "
                                      f"it or lower vapour_pressure")]


def liquid_state(p_free, volume, compliance):
    """The liquid state ``s = p_free - V/C`` of a node holding a cavity of volume ``V``.

    Parameters
    ----------
    p_free : float or ndarray
        [Pa] the pressure the node would take from the liquid alone over the step.
    volume : float or ndarray
        [m^3] the cavity's volume at the start of the step (0: none).
    compliance : float
        [m^3/Pa] the node's compliance ``C`` over the step (module docstring).

    Returns
    -------
    float or ndarray
        [Pa] ``s``; ``p_free`` itself where ``volume`` is 0.
    """
    return p_free - volume / compliance


def vapour_cavity(s, p_v: float, compliance):
    """Pressure and cavity volume of a node in the liquid state ``s``.

    Parameters
    ----------
    s : float or ndarray
        [Pa] the liquid state (:func:`liquid_state`; a lumped volume's pressure state).
    p_v : float
        [Pa] the cavity's pressure (gauge, :func:`vapour_pressure_gauge`).
    compliance : float
        [m^3/Pa] the node's compliance ``C``.

    Returns
    -------
    p : float or ndarray
        [Pa] ``max(s, p_v)``.
    volume : float or ndarray
        [m^3] ``C max(p_v - s, 0)``: the cavity left at the end of the step.
    """
    return np.maximum(s, p_v), compliance * np.maximum(p_v - s, 0.0)


@cython.cclass
class PortCavity:
    """A vapour cavity at a Q-type port that imposes its flow ``q`` (``p = c - Zc q``).

    Parameters
    ----------
    p_v : float
        [Pa] gauge pressure the cavity holds.

    Attributes
    ----------
    volume : float
        [m^3] the cavity's volume at the last communication point.
    """

    def __init__(self, p_v: float):
        self.p_v = p_v
        self.volume = 0.0

    def start(self, c: float, z: float, q: float) -> tuple[float, float]:
        """The port at the start time, no cavity yet: held at ``p_v`` if ``c - Zc q`` is below it.

        Parameters
        ----------
        c, z : float
            The wave [Pa] and impedance [Pa*s/m^3] of the connected C-type component.
        q : float
            [m^3/s] the flow the port imposes (from the C-type side into it).

        Returns
        -------
        p, q : float
            [Pa], [m^3/s] the port's pressure and flow.
        """
        return self._start(c, z, q)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _start(self, c: cython.double, z: cython.double, q: cython.double) -> tuple[cython.double, cython.double]:
        p: cython.double = port_pressure(c, z, q)
        if p < self.p_v:
            return self.p_v, port_flow(c, self.p_v, z)
        return p, q

    def step(self, c: float, z: float, q: float, h: float) -> tuple[float, float]:
        """The port at the end of a step of ``h``: the imposed flow, or ``p_v`` and a cavity.

        Parameters
        ----------
        c, z : float
            The new wave [Pa] and impedance [Pa*s/m^3] of the connected C-type component.
        q : float
            [m^3/s] the flow the port imposes at the end of the step.
        h : float
            [s] the step.

        Returns
        -------
        p, q : float
            [Pa], [m^3/s] exactly ``c - Zc q`` and ``q`` while there is no cavity and that pressure
            is not below ``p_v``; otherwise (module docstring, ``C = h/Zc``) ``p_v`` with the flow
            from the wave while the cavity lasts, or at its collapse the liquid pressure with the
            flow that fills it.
        """
        return self._step(c, z, q, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _step(self, c: cython.double, z: cython.double, q: cython.double,
              h: cython.double) -> tuple[cython.double, cython.double]:
        """:meth:`step`, compiled (:func:`liquid_state` and :func:`vapour_cavity` of one node)."""
        p: cython.double = port_pressure(c, z, q)
        if self.volume == 0.0 and p >= self.p_v:
            return p, q
        if not h > 0:  # a zero-length step: the cavity stays as it is
            return (self.p_v, port_flow(c, self.p_v, z)) if self.volume > 0 else self._start(c, z, q)
        compliance: cython.double = h / z
        s: cython.double = p - self.volume / compliance  # liquid_state
        below: cython.double = self.p_v - s  # vapour_cavity: np.maximum(s, p_v), C np.maximum(p_v - s, 0)
        self.volume = compliance * (0.0 if below < 0.0 else below)
        p = self.p_v if s < self.p_v else s
        return p, port_flow(c, p, z)
