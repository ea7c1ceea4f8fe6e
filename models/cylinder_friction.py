"""Friction on the piston: one object the cylinder holds and asks, one class per friction law.

The cylinder (:mod:`models.cylinder`) integrates the piston in two modes, sliding in a
direction ``d = +-1`` and stuck (``v = 0``), and locates the changes between them exactly:
velocity reversal, arrival at an end stop and break-away. A friction law tells it

- ``breakaway_force``: the largest force static friction holds, ``F_s`` [N]; a resting piston
  breaks away when the driving force ``A_p (p_A - p_B) + F_ext`` exceeds it, in the direction
  of that force (and pulls away from an end stop only by more than it);
- :meth:`PistonFriction.sliding`: the net force on the piston while it slides in direction
  ``d``, the driving force less friction, a function of the driving force and ``v`` that the
  equations of motion evaluate at every stage of the integration;
- ``damping`` [N*s/m]: the steepest slope of the sliding friction over ``v``, which bounds how
  fast the mechanical mode can be (the substep count);
- :meth:`PistonFriction.force`: the friction force the cylinder publishes, ``F_friction``.

:class:`CoulombStiction` is the thesis's law (eq 58, ``Ff = fc * m * g``) with a break-away
force and viscous friction. A new law (Stribeck's, say) is one more class with these four.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:  # pragma: no cover - types only
    from .cylinder import CylinderParameters


class PistonFriction:
    """What a friction law of the piston gives the cylinder (module docstring).

    Attributes
    ----------
    breakaway_force : float
        [N] the largest force static friction holds, ``F_s``.
    damping : float
        [N*s/m] the steepest slope of the sliding friction force over the velocity (>= 0).
    """

    breakaway_force: float
    damping: float

    def sliding(self, direction: float) -> Callable[[float, float], float]:  # pragma: no cover - abstract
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
        raise NotImplementedError

    def force(self, stuck: bool, drive: float, v: float, direction: float) -> float:  # pragma: no cover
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
        raise NotImplementedError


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

    def sliding(self, direction: float) -> Callable[[float, float], float]:
        """``net(drive, v) = drive - d F_c - b v`` (see :meth:`PistonFriction.sliding`)."""
        friction, b = direction * self.coulomb_force, self.viscous

        def net(drive: float, v: float) -> float:
            return drive - friction - b * v
        return net

    def force(self, stuck: bool, drive: float, v: float, direction: float) -> float:
        """``-clip(drive, -F_s, F_s)`` at rest, ``-d F_c - b v`` sliding (see :meth:`PistonFriction.force`)."""
        fs = self.breakaway_force
        return -max(-fs, min(fs, drive)) if stuck else -direction * self.coulomb_force - self.viscous * v


def piston_friction(params: CylinderParameters) -> PistonFriction:
    """The friction law of a cylinder with ``params``; today always :class:`CoulombStiction`
    (a parameter that chooses among laws would be read here).

    Parameters
    ----------
    params : CylinderParameters
        The cylinder's checked parameters: its ``coulomb_force``, ``breakaway_force`` and
        ``viscous_friction`` make the law.

    Returns
    -------
    PistonFriction
        A new friction law for the cylinder to hold.
    """
    return CoulombStiction(params.coulomb_force, params.breakaway_force, params.viscous_friction)
