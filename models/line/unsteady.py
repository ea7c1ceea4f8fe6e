"""Zielke's unsteady friction of a line (``friction: unsteady``), and the registry of the line's
friction strategies (:data:`LINE_FRICTIONS`).

See :mod:`models.line.friction` for the strategies' common part and the steady ones; this is the
third: the steady part plus Zielke's frequency-dependent part, ``R Q + (R/2) int W dQ/dt``, with
the weighting function ``W`` a sum of exponentials (:mod:`models.line.weighting`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cython
import numpy as np

from .friction import NoFriction, SteadyFriction, _new
from .weighting import Weighting, weighting

if not cython.compiled:  # compiled: cimported (unsteady.pxd)
    from ..numerics import numpy_sum
    from .friction import LineFriction

if TYPE_CHECKING:  # pragma: no cover - types only
    from .parameters import LineParameters


@cython.cclass
class UnsteadyFriction(LineFriction):
    """Steady plus Zielke's unsteady laminar friction, with the weighting ``weights``.

    Nodes ``0..N`` are stored as pressure ``P`` and flow ``Q`` (towards b), and per node the
    states ``y`` of the weighting function's terms (:mod:`models.line.weighting`); the impedance the
    ends publish grows by the implicit part, ``Bu = B + g sum(b_k)``.

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters (at least 2 sections, a viscosity > 0); every node starts
        at ``initial_pressure`` at rest, or in the steady ``initial_flow`` (whose terms' states are 0).
    weights : Weighting
        The sum of exponentials that approximates Zielke's weighting function, for the line's
        ``dimensionless_step``.
    """

    def __init__(self, params: LineParameters, weights: Weighting):
        super().__init__(params)
        n = params.sections
        self.weights = weights
        self.a_k, self.b_k = weights.recursion(params.dimensionless_step)
        self.a2_k = self.a_k**2
        dx = params.length / n
        self.g = dx * params.resistance / 4  # (dx/2) (R/2): half a characteristic times Zielke's R/2
        self.b_sum = float(self.b_k.sum())
        self.Bu = self.B + self.g * self.b_sum
        self.Zc = self.Bu
        self.P = params.initial_node_pressures()
        self.Q = np.full(n + 1, float(params.initial_flow))
        self.y = np.zeros((n + 1, len(self.a_k)))
        self.D = np.zeros(n + 1)  # (dx/2) * unsteady friction gradient at each node, now
        self._bind()

    def _bind(self) -> None:
        """Let the compiled step see the arrays (after a restore too)."""
        self._P, self._Q, self._y, self._D = self.P, self.Q, self.y, self.D
        self._a, self._b, self._a2 = self.a_k, self.b_k, self.a2_k

    def __reduce__(self):
        fields = (self.B, self.Bm, self.Zc, self.wave_a, self.wave_b, self.cavity_volume, self.g, self.b_sum, self.Bu)
        return (_new, (type(self),), (fields, dict(vars(self))))

    def __setstate__(self, state) -> None:
        fields, attributes = state
        vars(self).update(attributes)
        (self.B, self.Bm, self.Zc, self.wave_a, self.wave_b, self.cavity_volume, self.g, self.b_sum,
         self.Bu) = fields
        self._bind()

    @classmethod
    def from_parameters(cls, params: LineParameters) -> UnsteadyFriction:
        """As :meth:`LineFriction.from_parameters`, with the weighting set ``params.weighting``
        computed for the line's ``dimensionless_step``.

        Raises
        ------
        ValueError
            If ``params.weighting`` is not one of :data:`models.line.weighting.WEIGHTINGS`.
        """
        return cls(params, weighting(params.weighting, params.dimensionless_step))

    def advance(self, pa: float, qa: float, pb: float, qb: float) -> tuple[float, float]:
        """One step with unsteady friction (see :meth:`LineFriction.advance`).

        Along each characteristic the friction ``R Q + F`` is split in halves (the trapezoidal
        rule, as the steady case): the departure half from the node the wave leaves, ``D =
        (dx/2) F`` now, and the arrival half at the new node, whose unsteady part ``(dx/2)
        (R/2) sum(a_k y_k + b_k (Q_new - Q_old))`` is implicit in ``Q_new`` (``Bu = B + g
        sum(b_k)``) and known otherwise (``G``). At an end node the arrival half of the wave
        published now lands one step later, after the neighbour's flow of the coming step,
        which is not known yet: there it is taken with the flow held (``y_k -> a_k y_k``).
        """
        self._advance(pa, qa, pb, qb)
        return self.wave_a, self.wave_b

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, pa: cython.double, qa: cython.double, pb: cython.double, qb: cython.double) -> cython.void:
        """:meth:`advance` compiled. The terms' sums ``y @ a`` are summed in order (numpy's ``@``
        leaves the order to BLAS, so this differs from numpy in the last bits); ``sum`` as numpy
        sums (models.numerics.numpy_sum)."""
        P, Q, y, D, a, b = self._P, self._Q, self._y, self._D, self._a, self._b
        g: cython.double = self.g
        bm: cython.double = self.Bm
        n: cython.Py_ssize_t = P.shape[0] - 1
        terms: cython.Py_ssize_t = a.shape[0]
        i: cython.Py_ssize_t
        k: cython.Py_ssize_t
        self._end(0, pa, -qa)  # the end nodes now, from the inputs (at end a the flow towards b)
        self._end(n, pb, qb)
        # interior, in place left to right: cp, cm from the neighbours' values before this step (the
        # left one kept before it was overwritten; the ends' are the new ones, as numpy's slices have it)
        p_left: cython.double = P[0]
        q_left: cython.double = Q[0]
        d_left: cython.double = D[0]
        for i in range(1, n):
            dot: cython.double = 0.0
            for k in range(terms):
                dot += y[i, k] * a[k]
            known: cython.double = g * (dot - self.b_sum * Q[i])
            cp: cython.double = p_left + bm * q_left - d_left - known
            cm: cython.double = P[i + 1] - bm * Q[i + 1] + D[i + 1] + known
            q_new: cython.double = (cp - cm) / (2 * self.Bu)
            p_left, q_left, d_left = P[i], Q[i], D[i]  # the old values, for node i + 1
            for k in range(terms):
                y[i, k] = y[i, k] * a[k] + (q_new - Q[i]) * b[k]
            P[i] = 0.5 * (cp + cm)
            Q[i] = q_new
            D[i] = g * numpy_sum(y[i, :])
        g_a: cython.double = g * (self._dot_a2(0) - self.b_sum * Q[0])
        g_b: cython.double = g * (self._dot_a2(n) - self.b_sum * Q[n])
        self.wave_a = P[1] - bm * Q[1] + D[1] + g_a
        self.wave_b = P[n - 1] + bm * Q[n - 1] - D[n - 1] - g_b

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _end(self, i: cython.Py_ssize_t, p_end: cython.double, q_end: cython.double) -> cython.void:
        """End node ``i`` takes the input's pressure and flow; its terms see the flow's change."""
        k: cython.Py_ssize_t
        for k in range(self._a.shape[0]):
            self._y[i, k] = self._a[k] * self._y[i, k] + self._b[k] * (q_end - self._Q[i])
        self._P[i], self._Q[i] = p_end, q_end
        self._D[i] = self.g * numpy_sum(self._y[i, :])

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _dot_a2(self, i: cython.Py_ssize_t) -> cython.double:
        """``y[i] @ a2_k``, summed in order."""
        total: cython.double = 0.0
        k: cython.Py_ssize_t
        for k in range(self._a2.shape[0]):
            total += self._y[i, k] * self._a2[k]
        return total

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _node_pressure(self, i: cython.Py_ssize_t) -> cython.double:
        return float(self._P[i])

    def node_pressure(self, i: int) -> float:
        """``P_i`` at node ``i`` (see :meth:`LineFriction.node_pressure`)."""
        return float(self._node_pressure(i))


LINE_FRICTIONS: dict[str, type[LineFriction]] = {
    "steady": SteadyFriction,
    "none": NoFriction,
    "unsteady": UnsteadyFriction,
}
"""The strategy of each value of ``LineParameters.friction`` (the first is the default)."""
KERNEL_FRICTIONS = (SteadyFriction, NoFriction, UnsteadyFriction)
"""The strategies whose step the line's compiled kernel calls directly (exactly these types)."""


def line_friction(params: LineParameters) -> LineFriction:
    """The friction strategy that ``params.friction`` (and ``params.weighting``) choose.

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters.

    Returns
    -------
    LineFriction
        A new strategy holding the line's interior at its initial state.

    Raises
    ------
    KeyError
        If ``params.friction`` is not a key of :data:`LINE_FRICTIONS` (checked parameters have one).
    """
    return LINE_FRICTIONS[params.friction].from_parameters(params)
