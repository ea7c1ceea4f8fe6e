"""The hydraulic line: the method of characteristics and what it holds, a package of its own.

- :mod:`~models.line.moc` the MOC line (:class:`Line`, C-type ports ``a``, ``b``);
- :mod:`~models.line.parameters` its parameters (:class:`LineParameters`) and their rules;
- :mod:`~models.line.friction` its wall friction, one strategy per law (none, steady);
  :mod:`~models.line.unsteady` Zielke's unsteady friction and the registry of the frictions;
  :mod:`~models.line.weighting` the unsteady friction's weighting functions;
- :mod:`~models.line.cavitation` the discrete vapour cavities (DVCM) at its interior nodes;
- :mod:`~models.line.transfer` its transfer matrix (the exact line); :mod:`~models.line.fdm`
  the thesis's finite-difference line, for comparison.
"""

from .moc import Line
from .parameters import FRICTION_MODELS, MAX_SECTIONS, MAX_WAVE_SPEED_DEVIATION, LineParameters

__all__ = ["FRICTION_MODELS", "MAX_SECTIONS", "MAX_WAVE_SPEED_DEVIATION", "Line", "LineParameters"]
