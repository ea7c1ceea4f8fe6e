"""Friction on the piston: one object the cylinder holds and asks, one class per friction law.

The cylinder (:mod:`models.cylinder.model`) integrates the piston in two modes, sliding in a
direction ``d = +-1`` and stuck (``v = 0``), and locates the changes between them exactly:
velocity reversal, arrival at an end stop and break-away. A friction law tells it

- ``breakaway_force``: the largest force static friction holds, ``F_s`` [N]; a resting piston
  breaks away when the driving force ``A_p (p_A - p_B) + F_ext`` exceeds it, in the direction
  of that force (and pulls away from an end stop only by more than it);
- :meth:`PistonFriction.sliding`: the net force on the piston while it slides in direction
  ``d``, the driving force less friction, a function of the driving force and ``v`` that the
  equations of motion evaluate at every stage of the integration;
- ``damping`` [N*s/m]: the steepest slope of the sliding friction over ``v`` (or a bound on its
  magnitude), which bounds how fast the mechanical mode can be (the substep count);
- :meth:`PistonFriction.force`: the friction force the cylinder publishes, ``F_friction``.

:class:`CoulombStiction` is the thesis's law (eq 58, ``Ff = fc * m * g``) with a break-away
force and viscous friction. :class:`StribeckFriction` adds the Stribeck effect: sliding at ``v``,

    F_friction = -sign(v) [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v

the steady "Stribeck curve" of static, Coulomb and viscous friction in Armstrong-Helouvry, Dupont
and Canudas de Wit (1994), "A survey of models, analysis tools and compensation methods for the
control of machines with friction", Automatica 30(7), 1083-1138, section 2: ``delta = 1`` is
Tustin's exponential (1947), ``delta = 2`` Armstrong-Helouvry's Gaussian (1991) and the ``g(v)``
of the LuGre model (Canudas de Wit, Olsson, Astrom and Lischinsky 1995, IEEE TAC 40(3)). Simscape
Fluids' Cylinder Friction, ``F_C (1 + (K_brk - 1) exp(-c_v |v|)) sign(v) + f v``, and Modelica's
``MassWithStopAndFriction`` are the case ``delta = 1``; Simscape's Translational Friction is
another shape (a Stribeck term ``~ v/v_St exp(-(v/v_St)^2)`` that vanishes at ``v = 0``, and a
``tanh`` in place of stiction). The friction falls from ``F_s`` at ``v = 0`` (the force that broke
the piston away) to ``F_c`` over a few ``v_s`` and then grows with the viscous term, so it is
continuous at break-away; ``CoulombStiction`` with ``F_s > F_c`` drops from ``F_s`` to ``F_c`` there.

With ``u = |v|/v_s`` the Stribeck term's slope is ``-(F_s - F_c)/v_s * delta u^(delta-1)
exp(-u^delta)``, whose magnitude is largest where its derivative vanishes, ``u^delta = (delta -
1)/delta``: ``(F_s - F_c)/v_s * S(delta)`` with :func:`steepest_stribeck_slope` ``S(delta) =
delta ((delta-1)/delta)^((delta-1)/delta) exp(-(delta-1)/delta)`` (1 for ``delta = 1``, at
``v = 0``; sqrt(2/e) = 0.858 for ``delta = 2``, at ``v = v_s/sqrt(2)``; ``delta/e`` for large
``delta``). Below ``delta = 1`` the slope at ``v = 0`` is unbounded, so ``delta >= 1`` here.
A falling friction is a negative damping: it is what makes a piston driven through a spring
stick and slip, and its steepest slope, added to ``b``, is the law's ``damping``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable

import cython
from cython.cimports.libc.math import exp, fabs, pow

if TYPE_CHECKING:  # pragma: no cover - types only
    from .parameters import CylinderParameters


@cython.cclass
class PistonFriction:
    """What a friction law of the piston gives the cylinder (module docstring).

    Attributes
    ----------
    breakaway_force : float
        [N] the largest force static friction holds, ``F_s``.
    damping : float
        [N*s/m] the steepest slope of the sliding friction force over the velocity, or a bound on
        its magnitude (>= 0).
    """

    # C fields (friction.pxd): breakaway_force, damping

    def sliding(self, direction: float) -> Callable[[float, float], float]:
        """The net force law while the piston slides in ``direction``.

        Parameters
        ----------
        direction : float
            ``+1.0`` sliding towards chamber B (``v > 0``), ``-1.0`` towards chamber A.

        Returns
        -------
        callable
            ``net(drive, v)``: the driving force ``drive`` [N] less the friction at the velocity
            ``v`` [m/s], in N. It is called at every stage of the integration, so it should be
            a closure over plain numbers.
        """
        net = self._net

        def law(drive: float, v: float) -> float:
            return net(direction, drive, v)
        return law

    def force(self, stuck: bool, drive: float, v: float, direction: float) -> float:
        """The friction force on the piston, for the output ``F_friction``.

        Parameters
        ----------
        stuck : bool
            Whether the piston is at rest (stuck, or held at an end stop).
        drive : float
            [N] the driving force ``A_p (p_A - p_B) + F_ext``.
        v : float
            [m/s] the piston velocity.
        direction : float
            The sliding direction ``+-1.0`` (meaningless while stuck).

        Returns
        -------
        float
            [N] the friction force, positive towards chamber B (+x).
        """
        return self._force(stuck, drive, v, direction)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _net(self, direction: cython.double, drive: cython.double, v: cython.double) -> cython.double:
        """:meth:`sliding`'s law, compiled: the driving force less the sliding friction [N]."""
        return drive

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _force(self, stuck: cython.bint, drive: cython.double, v: cython.double,
               direction: cython.double) -> cython.double:
        """:meth:`force`, compiled."""
        return 0.0

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _static(self, drive: cython.double) -> cython.double:
        """[N] static friction, ``-clip(drive, -F_s, F_s)``."""
        fs: cython.double = self.breakaway_force
        held: cython.double = drive if drive < fs else fs  # min(fs, drive)
        return -(held if held > -fs else -fs)


@cython.cclass
class CoulombStiction(PistonFriction):
    """Coulomb friction with stiction and viscous friction (thesis eq 58).

    Sliding, ``F_friction = -d F_c - b v``; at rest, static friction holds up to ``F_s``:
    ``F_friction = -clip(drive, -F_s, F_s)``.

    Parameters
    ----------
    coulomb_force : float
        [N] ``F_c = fc m g``.
    breakaway_force : float
        [N] ``F_s >= F_c``, the largest force static friction holds.
    viscous : float
        [N*s/m] the viscous friction coefficient ``b``.
    """

    def __init__(self, coulomb_force: float, breakaway_force: float, viscous: float):
        self.coulomb_force = coulomb_force
        self.breakaway_force = breakaway_force
        self.viscous = viscous
        self.damping = viscous

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _net(self, direction: cython.double, drive: cython.double, v: cython.double) -> cython.double:
        """``net(drive, v) = drive - d F_c - b v`` (see :meth:`PistonFriction.sliding`)."""
        return drive - direction * self.coulomb_force - self.viscous * v

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _force(self, stuck: cython.bint, drive: cython.double, v: cython.double,
               direction: cython.double) -> cython.double:
        """``-clip(drive, -F_s, F_s)`` at rest, ``-d F_c - b v`` sliding (see :meth:`PistonFriction.force`)."""
        if stuck:
            return self._static(drive)
        return -direction * self.coulomb_force - self.viscous * v


def steepest_stribeck_slope(exponent: float) -> float:
    """The largest ``|d/du exp(-u^delta)| = delta u^(delta-1) exp(-u^delta)`` over ``u >= 0``.

    Parameters
    ----------
    exponent : float
        [1] the Stribeck exponent ``delta >= 1``.

    Returns
    -------
    float
        [1] ``delta ((delta-1)/delta)^((delta-1)/delta) exp(-(delta-1)/delta)``, reached at
        ``u^delta = (delta-1)/delta`` (module docstring); 1 for ``delta = 1``.
    """
    w = (exponent - 1.0) / exponent
    return exponent * w**w * math.exp(-w)


@cython.cclass
class StribeckFriction(PistonFriction):
    """Stribeck friction: static, Coulomb and viscous (Armstrong-Helouvry et al. 1994).

    Sliding in direction ``d``, ``F_friction = -d [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v``;
    at rest, static friction holds up to ``F_s``: ``F_friction = -clip(drive, -F_s, F_s)``.

    Parameters
    ----------
    coulomb_force : float
        [N] ``F_c = fc m g``.
    breakaway_force : float
        [N] ``F_s >= F_c``, the largest force static friction holds and the friction at ``v -> 0``.
    viscous : float
        [N*s/m] the viscous friction coefficient ``b``.
    velocity : float
        [m/s] the Stribeck velocity ``v_s > 0``.
    exponent : float
        [1] the Stribeck exponent ``delta >= 1``.
    """

    def __init__(self, coulomb_force: float, breakaway_force: float, viscous: float, velocity: float,
                 exponent: float):
        self.coulomb_force = coulomb_force
        self.breakaway_force = breakaway_force
        self.viscous = viscous
        self.velocity = velocity
        self.exponent = exponent
        self.drop = breakaway_force - coulomb_force
        self.damping = viscous + self.drop / velocity * steepest_stribeck_slope(exponent)
        self._u_max = 746.0 ** (1.0 / exponent)
        """``|v|/v_s`` beyond which ``exp(-u^delta)`` is 0.0 in double precision (and ``u^delta``
        could overflow): the ratio is clipped there."""

    def stribeck(self, v: float) -> float:
        """[N] the Stribeck term ``(F_s - F_c) exp(-(|v|/v_s)^delta)`` at the velocity ``v`` [m/s]."""
        return self._stribeck(v)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _stribeck(self, v: cython.double) -> cython.double:
        return self.drop * exp(-pow(self._ratio(v), self.exponent))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _ratio(self, v: cython.double) -> cython.double:
        """``min(|v|/v_s, u_max)``."""
        u: cython.double = fabs(v) / self.velocity
        return self._u_max if self._u_max < u else u

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _net(self, direction: cython.double, drive: cython.double, v: cython.double) -> cython.double:
        """``net(drive, v) = drive - d [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v``
        (see :meth:`PistonFriction.sliding`)."""
        coulomb: cython.double = direction * self.coulomb_force
        drop: cython.double = direction * self.drop
        return drive - (coulomb + drop * exp(-pow(self._ratio(v), self.exponent))) - self.viscous * v

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _force(self, stuck: cython.bint, drive: cython.double, v: cython.double,
               direction: cython.double) -> cython.double:
        """``-clip(drive, -F_s, F_s)`` at rest, ``-d [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v``
        sliding (see :meth:`PistonFriction.force`)."""
        if stuck:
            return self._static(drive)
        return -direction * (self.coulomb_force + self._stribeck(v)) - self.viscous * v


def piston_friction(params: CylinderParameters) -> PistonFriction:
    """The friction law of a cylinder with ``params``: :class:`CoulombStiction` (the thesis's,
    today's code path) with ``stribeck_velocity = 0``, :class:`StribeckFriction` with ``> 0``.

    Parameters
    ----------
    params : CylinderParameters
        The cylinder's checked parameters: its ``coulomb_force``, ``breakaway_force``,
        ``viscous_friction``, ``stribeck_velocity`` and ``stribeck_exponent`` make the law.

    Returns
    -------
    PistonFriction
        A new friction law for the cylinder to hold.
    """
    if params.stribeck_velocity > 0.0:
        return StribeckFriction(params.coulomb_force, params.breakaway_force, params.viscous_friction,
                                params.stribeck_velocity, params.stribeck_exponent)
    return CoulombStiction(params.coulomb_force, params.breakaway_force, params.viscous_friction)
