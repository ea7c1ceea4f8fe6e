"""Running component instances in-process from ``models``, with the FMUs' interface.

The same master and the same coupling as :mod:`orchestrator.core.fmu_backend`, without FMI: each
instance is the ``models`` component of the same name, its variables found by the same names.
It exists to show that the FMI layer adds nothing (a test runs a scenario both ways and
compares), and as the reference the benchmark measures the FMI cost against.
"""

from __future__ import annotations

import math
from typing import Any

from models import COMPONENTS, ParameterError, StepError

from .errors import InitializationFailed, SimulationError
from .system import Instance


class InProcessBackend:
    """Creates :class:`InProcessInstance` objects."""

    name = "in-process"

    def instantiate(self, instance: Instance) -> "InProcessInstance":
        if instance.type.name not in COMPONENTS:
            raise SimulationError(instance.name, None, f"{instance.type.name} has no in-process model "
                                                       f"(models: {', '.join(COMPONENTS)})")
        return InProcessInstance(instance)

    def close(self) -> None:
        pass


class InProcessInstance:
    """One ``models`` component behind the instance interface."""

    def __init__(self, instance: Instance):
        self.name = instance.name
        self.log: list[str] = []
        self._cls = COMPONENTS[instance.type.name]
        self._values: dict[str, Any] = {}
        self._attrs = {v.name: v.attr for v in self._cls.INPUTS + self._cls.OUTPUTS}
        self._held: dict[str, float] = {}  # inputs set before initialisation ends
        self._model = None
        self._start_time = 0.0

    def set_parameters(self, values: dict[str, Any]) -> None:
        self._values.update(values)

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self._start_time = start_time

    def calculated(self, name: str) -> float:
        try:
            return float(getattr(self._cls.Parameters(**self._values), name))
        except (ArithmeticError, ValueError):
            return math.nan  # non-physical parameters: initialize() says which

    def initialize(self) -> None:
        try:
            self._model = self._cls(self._cls.Parameters(**self._values))
        except ParameterError as e:
            raise InitializationFailed([(p.name, str(p)) for p in e.problems]) from None
        for attr, value in self._held.items():
            setattr(self._model, attr, value)
        self._model.start(self._start_time)

    def handles(self, names: list[str]) -> list[str]:
        return [self._attrs[name] for name in names]

    def get(self, attrs: list[str]) -> list[float]:
        model = self._model
        return [float(getattr(model, a)) for a in attrs]

    def set(self, attrs: list[str], values) -> None:
        model = self._model
        if model is None:
            self._held.update(zip(attrs, values))
            return
        for a, value in zip(attrs, values):
            setattr(model, a, value)

    def do_step(self, t: float, h: float) -> None:
        try:
            self._model.step(t, h)
        except StepError as e:
            raise SimulationError(self.name, t, str(e)) from None

    @property
    def warnings(self) -> list[str]:
        """What the model noted (a pressure below vacuum), as the FMU logs it."""
        return list(self._model.warnings) if self._model is not None else []

    def close(self) -> None:
        self._model = None
