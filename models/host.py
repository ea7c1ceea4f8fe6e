"""One model's life cycle, the same whoever hosts it.

The FMU slave (``fmus/_component.py``'s ``ComponentSlave``) and the in-process backend
(``orchestrator/core/inprocess.py``'s ``InProcessInstance``) both wrap a :class:`ModelHost`, so
that a component behaves alike in an FMI tool and in-process. The life cycle is FMI 2.0's:

1. Parameters are noted (:attr:`ModelHost.values`, the defaults for the others) and inputs set
   (:meth:`ModelHost.set_input`). Until initialisation ends a provisional model holds the inputs
   and gives the outputs (a master may read them in initialisation mode to propagate start
   values): built from the defaults, or restarted from the parameters so far by the host.
2. When initialisation ends the model is built from the parameters (its class checks them:
   ``ParameterError`` with every problem) and started at :attr:`ModelHost.start_time`, with the
   inputs set so far (:meth:`ModelHost.restart`).
3. It steps: :meth:`ModelHost.step` (the model's kernel, then Python for what it left), or
   :meth:`ModelHost.after_kernel` after a C caller stepped the kernel (:meth:`ModelHost.kernel`);
   each hands out the warnings the model noted since, once each.
"""

from __future__ import annotations

import math
from typing import Any

from .interface import Model


class ModelHost:
    """The life cycle of one model of the class ``cls`` (module docstring).

    Parameters
    ----------
    cls : type
        A :class:`~models.interface.Model` subclass (``models.COMPONENTS``).

    Attributes
    ----------
    values : dict[str, Any]
        Each parameter's value, SI: its default until set.
    start_time : float
        [s] where the model starts.
    stop_time : float
        [s] the experiment's stop time, infinite until a host gives one: the model's
        :attr:`~models.interface.Model.stop_time`, where a fixed-step one takes a shorter last step.
    model : Model
        The model: the provisional one until :attr:`started`.
    inputs_set : set of str
        The input attributes set so far, which a restart carries to the new model.
    started : bool
        Whether initialisation has ended (the host sets it once :meth:`restart` succeeded).
    """

    def __init__(self, cls: type[Model]):
        self.cls = cls
        self.values: dict[str, Any] = {f.name: f.default for f in cls.Parameters.declarations()}
        self.start_time = 0.0
        self.stop_time = math.inf
        self.model: Model = cls(cls.Parameters())
        self.inputs_set: set[str] = set()
        self.started = False
        self._warned = 0  # the model's warnings handed out so far

    def parameters(self):
        """The component's ``Parameters`` of the values noted (not checked: the model checks them)."""
        return self.cls.Parameters(**self.values)

    def calculated(self, name: str) -> float:
        """A calculated parameter (``wave_travel_time``, ``communication_step``) of the values noted,
        SI; NaN for non-physical values (:meth:`restart` says which)."""
        try:
            return float(getattr(self.parameters(), name))
        except (ArithmeticError, ValueError):
            return math.nan

    def set_input(self, attr: str, value: float) -> None:
        """Set the model's input attribute ``attr``, noted for a restart."""
        setattr(self.model, attr, value)
        self.inputs_set.add(attr)

    def restart(self, params) -> None:
        """A new model from ``params``, with the inputs set so far, started at :attr:`start_time`.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule (the model is then unchanged).
        """
        held = {attr: getattr(self.model, attr) for attr in self.inputs_set}
        model = self.cls(params)
        for attr, value in held.items():
            setattr(model, attr, value)
        model.stop_time = self.stop_time
        model.start(self.start_time)
        self.model, self._warned = model, 0

    def step(self, t: float, h: float) -> list[str]:
        """Step the model from ``t`` by ``h`` [s]; the warnings it noted since the last step.

        Raises
        ------
        StepError
            Where the model refuses the step.
        """
        self.model.step(t, h)
        return self.new_warnings()

    def after_kernel(self, code: int, t: float, h: float) -> list[str]:
        """What the model's kernel left to Python (``code``) at the step from ``t`` by ``h`` [s],
        after a C caller stepped it; the warnings noted since (as :meth:`step`)."""
        self.model._after_kernel(code, t, h)
        return self.new_warnings()

    def new_warnings(self) -> list[str]:
        """The model's warnings not handed out before."""
        warnings = self.model.warnings
        if len(warnings) <= self._warned:
            return []
        new = list(warnings[self._warned:])
        self._warned = len(warnings)
        return new

    def kernel(self):
        """The model's compiled step for a C caller once initialisation has ended, else ``None``
        (:meth:`models.interface.Model.kernel`)."""
        return self.model.kernel() if self.started else None

    def state(self) -> tuple:
        """What a saved state holds: the values, start time, inputs set, model and :attr:`started`."""
        return self.values, self.start_time, self.inputs_set, self.model, self.started

    def restore(self, state: tuple) -> None:
        """Take a :meth:`state` back (its warnings counted as handed out)."""
        self.values, self.start_time, self.inputs_set, self.model, self.started = state
        self._warned = len(self.model.warnings)
