"""The four-way servovalve, a package of its own.

- :mod:`~models.valve.servovalve` the servovalve (:class:`Servovalve`, Q-type ports ``A``, ``B``
  and the optional ``P``, ``T``);
- :mod:`~models.valve.parameters` its parameters (:class:`ServovalveParameters`);
- :mod:`~models.valve.ports` its port pressures over a step;
- :mod:`~models.valve.spool` its spool (static, first or second order);
- :mod:`~models.valve.metering` the full metering: lap, null leakage, the P and T nodes.
"""

from .parameters import ServovalveParameters
from .servovalve import Servovalve

__all__ = ["Servovalve", "ServovalveParameters"]
