"""The double-rod cylinder, a package of its own.

- :mod:`~models.cylinder.model` the cylinder (:class:`Cylinder`, Q-type ports ``A``, ``B``);
- :mod:`~models.cylinder.parameters` its parameters (:class:`CylinderParameters`);
- :mod:`~models.cylinder.piston` the piston's equations over a step (RK4, mode changes);
- :mod:`~models.cylinder.friction` its friction laws (Coulomb with stiction, Stribeck).
"""

from .model import Cylinder
from .parameters import CylinderParameters

__all__ = ["Cylinder", "CylinderParameters"]
