"""Wall friction of a line, one strategy per model: none, steady (laminar) or unsteady (Zielke).

A :class:`~models.line.Line` holds one strategy, made by :func:`line_friction` from its
parameters' ``friction`` (and ``weighting``), and asks it once per step for the interior of the
method of characteristics: :meth:`LineFriction.advance` takes the end nodes' pressures and
flows, moves every wave one section on with the strategy's friction terms, and returns the waves
``c_a``, ``c_b`` the line publishes. The strategy keeps the interior nodes' state, in the form
its terms need; the line does not branch on it.

Every strategy has the steady part of thesis eq 27-28 (the trapezoidal rule along each
characteristic) in ``B = Zc + R dx/2`` and ``Bm = Zc - R dx/2``:

- :class:`SteadyFriction`: ``R = 128 mu/(pi D^4)`` (eq 9), the thesis's "average friction".
  The interior nodes are stored as the two characteristic values that arrived at them, ``u = CP``
  and ``w = CM``; then ``P = (u + w)/2``, ``Q = (u - w)/(2B)``, and a node sends on ``P + Bm Q = w
  + alpha (u - w)`` to the right and ``P - Bm Q = u - alpha (u - w)`` to the left, ``alpha =
  Zc/B``: four array operations a step whatever ``N``.
- :class:`NoFriction`: the same with ``R = 0`` (``B = Bm = Zc``, a lossless line).
- :class:`UnsteadyFriction`: the steady part plus Zielke's frequency-dependent part, ``R Q +
  (R/2) int W dQ/dt``, with the weighting function ``W`` a sum of exponentials
  (:mod:`models.line.weighting`). The nodes are stored as ``P``, ``Q`` with the terms' states; the
  published impedance grows by the implicit part of the friction (see
  :meth:`UnsteadyFriction.advance`).

A new friction law is one more class with ``advance``, ``node_pressure`` and the impedance
``Zc`` it publishes, and one entry in :data:`models.line.unsteady.LINE_FRICTIONS` (with
:class:`UnsteadyFriction` there).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cython
import numpy as np

if TYPE_CHECKING:  # pragma: no cover - types only
    from .parameters import LineParameters


@cython.cclass
class LineFriction:
    """Base of the line friction strategies: the steady (trapezoidal) part common to all.

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters.

    Attributes
    ----------
    B : float
        [Pa*s/m^3] ``Zc + R dx/2``, the impedance along a characteristic with the arrival half
        of the steady friction.
    Bm : float
        [Pa*s/m^3] ``Zc - R dx/2``, the same with the departure half.
    Zc : float
        [Pa*s/m^3] the characteristic impedance both ends publish.
    cavity_volume : float
        [m^3] the vapour cavities' total volume (0: these strategies have none, models.line.cavitation).
    """

    # C fields (friction.pxd): B, Bm, Zc and wave_a, wave_b [Pa], the waves of the last
    # advance, where the compiled step leaves them; cavity_volume [m^3] (0 but with cavities).

    def __init__(self, params: LineParameters):
        self.cavity_volume = 0.0
        zc = params.impedance
        half_friction = params.half_friction
        self.B = zc + half_friction
        self.Bm = zc - half_friction
        self.Zc = self.B

    @classmethod
    def from_parameters(cls, params: LineParameters) -> LineFriction:
        """The strategy for a line with ``params`` (the factory :func:`line_friction` calls it).

        Parameters
        ----------
        params : LineParameters
            The line's checked parameters: its sections, impedance, resistance and initial pressure.

        Returns
        -------
        LineFriction
            A new strategy with the line's initial state.
        """
        return cls(params)

    def advance(self, pa: float, qa: float, pb: float, qb: float) -> tuple[float, float]:  # pragma: no cover
        """Move every wave one section on, the end nodes taking the inputs of this step.

        Parameters
        ----------
        pa, pb : float
            [Pa] pressures at ends ``a`` and ``b`` (the line's inputs ``a.p``, ``b.p``).
        qa, qb : float
            [m^3/s] flows out of the line at ends ``a`` and ``b`` (the inputs ``a.q``, ``b.q``).

        Returns
        -------
        c_a, c_b : float
            [Pa] the waves leaving the nodes next to the ends, which the line publishes.
        """
        raise NotImplementedError

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, pa: cython.double, qa: cython.double, pb: cython.double, qb: cython.double) -> cython.void:
        """:meth:`advance` compiled, the waves left in ``wave_a``, ``wave_b`` (the strategies')."""

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _node_pressure(self, i: cython.Py_ssize_t) -> cython.double:
        """:meth:`node_pressure` compiled (the strategies')."""
        return 0.0

    def node_pressure(self, i: int) -> float:  # pragma: no cover - abstract
        """The pressure at interior node ``i``.

        Parameters
        ----------
        i : int
            Node index, ``1 <= i <= N - 1``.

        Returns
        -------
        float
            [Pa] the node's pressure after the last step.
        """
        raise NotImplementedError


@cython.cclass
class SteadyFriction(LineFriction):
    """Steady laminar friction, ``R = 128 mu/(pi D^4)`` per unit length (thesis eq 9, 27-28).

    The interior nodes ``1..N-1`` are stored as the characteristic values ``u = CP`` and
    ``w = CM`` that arrived at them (module docstring). :meth:`_advance` is the step, compiled
    (:mod:`models._compiled`); ``u`` and ``w`` are numpy arrays it works on in place.

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters; every node starts at ``initial_pressure`` at rest, or
        with the steady ``initial_flow`` Q0 and its friction drop (``u = P + B Q0``, ``w = P - B Q0``).
    """

    # C fields (friction.pxd): alpha, and _u, _w, the compiled step's views of u and w.

    def __init__(self, params: LineParameters):
        super().__init__(params)
        self.alpha = params.impedance / self.B
        p0, q0 = float(params.initial_pressure), float(params.initial_flow)
        if q0 == 0.0:
            self.u = np.full(params.sections - 1, p0)
            self.w = np.full(params.sections - 1, p0)
        else:
            p = params.initial_node_pressures()[1:-1]
            self.u, self.w = p + self.B * q0, p - self.B * q0
        SteadyFriction._bind(self)  # (a subclass binds its own arrays when it has made them)

    def _bind(self) -> None:
        """Let the compiled step see the arrays ``u`` and ``w`` (after a restore too)."""
        self._u = self.u
        self._w = self.w

    def __setstate__(self, state) -> None:
        fields, attributes = state
        vars(self).update(attributes)
        self.B, self.Bm, self.Zc, self.wave_a, self.wave_b, self.alpha = fields
        self._bind()

    def __reduce__(self):
        fields = (self.B, self.Bm, self.Zc, self.wave_a, self.wave_b, self.alpha)
        attributes = {k: v for k, v in vars(self).items() if k not in ("_u", "_w")}
        return (_new, (type(self),), (fields, attributes))

    def advance(self, pa: float, qa: float, pb: float, qb: float) -> tuple[float, float]:
        """One step of the interior nodes (see :meth:`LineFriction.advance`)."""
        self._advance(pa, qa, pb, qb)
        return self.wave_a, self.wave_b

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _advance(self, pa: cython.double, qa: cython.double, pb: cython.double, qb: cython.double) -> cython.void:
        """:meth:`advance`, the waves left in ``wave_a``, ``wave_b``. Each node ``i`` sends
        ``right = w + alpha (u - w)`` to node ``i + 1`` and ``left = u - alpha (u - w)`` to
        node ``i - 1``; the end nodes send ``pa - Bm qa`` (end a: ``P0 + Bm Qx0``, ``Qx0 = -a.q``)
        and ``pb - Bm qb`` (end b: ``PN - Bm QxN``, ``QxN = b.q``). One pass in place: a node's
        new ``u`` is its left neighbour's old values, read the pass before."""
        u, w = self._u, self._w
        alpha: cython.double = self.alpha
        bm: cython.double = self.Bm
        m: cython.Py_ssize_t = u.shape[0]
        arriving: cython.double = pa - bm * qa
        i: cython.Py_ssize_t
        for i in range(m):
            ui: cython.double = u[i]
            wi: cython.double = w[i]
            d: cython.double = alpha * (ui - wi)
            u[i] = arriving
            arriving = wi + d
            if i > 0:
                w[i - 1] = ui - d
        w[m - 1] = pb - bm * qb
        u0: cython.double = float(u[0])  # (float: on the pure path a numpy scalar otherwise)
        w0: cython.double = float(w[0])
        un: cython.double = float(u[m - 1])
        wn: cython.double = float(w[m - 1])
        self.wave_a = u0 - alpha * (u0 - w0)
        self.wave_b = wn + alpha * (un - wn)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _node_pressure(self, i: cython.Py_ssize_t) -> cython.double:
        return float(0.5 * (self._u[i - 1] + self._w[i - 1]))

    def node_pressure(self, i: int) -> float:
        """``P_i = (u + w)/2`` at interior node ``i`` (see :meth:`LineFriction.node_pressure`)."""
        return float(self._node_pressure(i))


def _new(cls):
    """An empty strategy of ``cls``, for unpickling (``__setstate__`` fills it)."""
    return cls.__new__(cls)


@cython.cclass
class NoFriction(SteadyFriction):
    """No wall friction: the steady scheme with ``R = 0`` (the parameters' resistance with ``friction:
    none``), so ``B = Bm = Zc`` and ``alpha = 1``.

    Parameters
    ----------
    params : LineParameters
        The line's checked parameters.
    """
