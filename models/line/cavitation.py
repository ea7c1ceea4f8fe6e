"""The discrete vapour cavity model (DVCM) at a line's interior MOC nodes (``cavitation: dvcm``).

Wylie & Streeter, *Fluid Transients in Systems* (1993), ch. 8, and Bergant, Simpson & Tijsseling
(2006), "Water hammer with column separation: a historical review", J. Fluids Struct. 22: at a
node whose pressure would fall below the vapour pressure ``p_v``, or that holds a cavity, the
pressure is ``p_v`` and the node has two flows, the upstream ``Qu`` from the C+ characteristic
and the downstream ``Qd`` from the C-:

    P + B Qu = CP,      P - B Qd = CM,      dV/dt = Qd - Qu,

the cavity volume ``V`` integrated with the weighting ``psi = 1`` (implicit: ``V' = V + h (Qd -
Qu)`` with the flows at the end of the step). Eliminating the flows, ``P = (CP + CM)/2 + (B/2)
(Qd - Qu)``, so the node is a compliance ``C = 2 h/B`` behind the liquid pressure ``(CP + CM)/2``,
and :func:`models.cavitation.vapour_cavity` gives ``P`` and ``V'``, with the collapse that
closes the cavity within the step (mass exact, :mod:`models.cavitation`). The cavity lives on
the Courant-1 grid of :mod:`models.line.moc`, where every node is computed at every step from its
neighbours one step earlier (the usual DVCM is written on the staggered grid of ``2 dt``; its
volume equation is the same with ``h`` for ``2 dt``).

The nodes are stored as in :class:`~models.line.friction.SteadyFriction`, the characteristic
values ``u = CP`` and ``w = CM`` that arrived, and besides them the pressure ``P``, the cavity
volume ``V`` and ``e = 2 alpha (P - (u + w)/2)`` (``alpha = Zc/B``); a node sends ``P + Bm Qd =
w + alpha (u - w) + e`` to the right and ``P - Bm Qu = u - alpha (u - w) + e`` to the left. At a
node without a cavity ``e`` is exactly 0 and these are the steady scheme's values to the bit, so
a run that stays above ``p_v`` equals the run without cavitation.

The end nodes belong to the connected Q-type components (their ``p = c - Zc q``): a cavity there
is theirs (:class:`models.cavitation.PortCavity` for the flow source). Only the steady scheme
(``friction: steady`` or ``none``) has cavities; unsteady friction's weighting-function states
would need the two flows of a cavity, which Zielke's model does not define.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cython
import numpy as np

from ..cavitation import vapour_pressure_gauge

if not cython.compiled:  # compiled: cimported (cavitation.pxd)
    from ..numerics import numpy_sum
    from .friction import SteadyFriction

if TYPE_CHECKING:  # pragma: no cover - types only
    from .parameters import LineParameters


@cython.cclass
class VapourCavities(SteadyFriction):
    """DVCM at the interior nodes, on the steady scheme (:class:`~models.line.friction.SteadyFriction`).

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters (``cavitation: dvcm``).

    Attributes
    ----------
    P : ndarray
        [Pa] pressure at nodes ``1..N-1``.
    volume : ndarray
        [m^3] cavity volume at nodes ``1..N-1`` (0 where there is none).
    compliance : float
        [m^3/Pa] ``2 h/B``, a node's compliance over the step.
    p_v : float
        [Pa] gauge pressure a cavity holds.
    """

    def __init__(self, params: LineParameters):
        super().__init__(params)
        self.p_v = vapour_pressure_gauge(params.vapour_pressure, params.atmospheric_pressure)
        self.compliance = 2 * params.communication_step / self.B
        self.two_alpha = 2 * self.alpha
        self.P = 0.5 * (self.u + self.w)
        self.volume = np.zeros_like(self.P)
        self.e = np.zeros_like(self.P)
        self._bind()

    def _bind(self) -> None:
        """Let the compiled step see the arrays (after a restore too)."""
        SteadyFriction._bind(self)
        self._P, self._volume, self._e = self.P, self.volume, self.e

    def __reduce__(self):
        fields = (self.p_v, self.compliance, self.two_alpha, self.cavity_volume)
        return (_restored, (type(self), SteadyFriction.__reduce__(self)[2], fields))

    def _restore(self, state, fields) -> None:
        self.__setstate__(state)
        self.p_v, self.compliance, self.two_alpha, self.cavity_volume = fields
        self._bind()

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, pa: cython.double, qa: cython.double, pb: cython.double, qb: cython.double) -> cython.void:
        """One step of the interior nodes with their cavities (see :meth:`LineFriction.advance`): a
        node sends ``w + alpha (u - w) + e`` to the right and ``u - alpha (u - w) + e`` to the
        left; its liquid state ``(u + w)/2 - V/C`` then gives ``P = max(s, p_v)`` and the cavity
        ``V = C max(p_v - s, 0)`` (models.cavitation), and ``e = 2 alpha (P - (u + w)/2)``."""
        u, w, e, P, volume = self._u, self._w, self._e, self._P, self._volume
        alpha: cython.double = self.alpha
        bm: cython.double = self.Bm
        m: cython.Py_ssize_t = u.shape[0]
        arriving: cython.double = pa - bm * qa
        i: cython.Py_ssize_t
        for i in range(m):  # the waves on, in place (as SteadyFriction._advance), with the old e
            ui: cython.double = u[i]
            wi: cython.double = w[i]
            d: cython.double = alpha * (ui - wi)
            u[i] = arriving
            arriving = wi + d + e[i]
            if i > 0:
                w[i - 1] = ui - d + e[i]
        w[m - 1] = pb - bm * qb
        for i in range(m):
            liquid: cython.double = 0.5 * (u[i] + w[i])
            s: cython.double = liquid - volume[i] / self.compliance  # liquid_state
            P[i] = self.p_v if s < self.p_v else s  # vapour_cavity: np.maximum(s, p_v), a NaN kept
            below: cython.double = self.p_v - s
            volume[i] = self.compliance * (0.0 if below < 0.0 else below)
            e[i] = self.two_alpha * (P[i] - liquid)
        self.cavity_volume = numpy_sum(volume)
        u0: cython.double = float(u[0])
        w0: cython.double = float(w[0])
        un: cython.double = float(u[m - 1])
        wn: cython.double = float(w[m - 1])
        self.wave_a = u0 - alpha * (u0 - w0) + float(e[0])
        self.wave_b = wn + alpha * (un - wn) + float(e[m - 1])

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _node_pressure(self, i: cython.Py_ssize_t) -> cython.double:
        return float(self._P[i - 1])

    def node_pressure(self, i: int) -> float:
        """``P_i`` at interior node ``i`` (see :meth:`LineFriction.node_pressure`)."""
        return float(self._node_pressure(i))


def _restored(cls, state, fields):
    """A strategy of ``cls`` from its pickled state (:meth:`VapourCavities.__reduce__`)."""
    strategy = cls.__new__(cls)
    strategy._restore(state, fields)
    return strategy


@cython.cclass
class SteadyFrictionCavities(VapourCavities):
    """DVCM with steady laminar friction (:class:`~models.line.friction.SteadyFriction`)."""


@cython.cclass
class NoFrictionCavities(VapourCavities):
    """DVCM on a lossless line (:class:`~models.line.friction.NoFriction`): ``R = 0``."""


LINE_CAVITIES = {"steady": SteadyFrictionCavities, "none": NoFrictionCavities}
"""The DVCM strategy for each ``friction`` it supports (:data:`models.line.parameters.DVCM_FRICTIONS`)."""
KERNEL_CAVITIES = (SteadyFrictionCavities, NoFrictionCavities)
"""The strategies whose step the line's compiled kernel calls directly (exactly these types)."""


def line_cavities(params: LineParameters) -> VapourCavities:
    """The DVCM strategy for a line with ``params`` (``cavitation: dvcm``).

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters.

    Returns
    -------
    VapourCavities
        A new strategy holding the line's interior at its initial state, without cavities.
    """
    return LINE_CAVITIES[params.friction].from_parameters(params)

