"""The master's contracts: what a backend and the instances it makes must offer.

Two backends implement them: :class:`~orchestrator.core.fmu_backend.FmuBackend` (the FMUs through
FMPy) and :class:`~orchestrator.core.inprocess.InProcessBackend` (the same ``models`` classes called
directly). :mod:`orchestrator.core.master` uses nothing else of either.
"""

from __future__ import annotations

from typing import Any, Protocol, Sequence, runtime_checkable

from .system import Instance


@runtime_checkable
class ComponentInstance(Protocol):
    """One instantiated component, driven through the FMI 2.0 co-simulation life cycle.

    ``handles(names)`` turns variable names into whatever ``get`` and ``set`` take (made once,
    before the run: the per-step calls take no names); values are SI floats.
    """

    name: str
    """The instance's name in the scenario (``line_a``), for messages."""
    warnings: list[str]
    """What the component logged as warnings (a pressure below vacuum), for ``run.json``."""

    def set_parameters(self, values: dict[str, Any]) -> None:
        """Set parameters (SI, or a string or integer where the parameter is one)."""

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        """Set up the experiment [s] and enter initialisation mode."""

    def calculated(self, name: str) -> float:
        """A calculated parameter's value (a line's ``wave_travel_time``, ``communication_step``)."""

    def initialize(self) -> None:
        """Leave initialisation mode (:class:`~orchestrator.core.errors.InitializationFailed` if a
        parameter is rejected)."""

    def handles(self, names: Sequence[str]) -> Any:
        """Handles of the variables ``names`` for :meth:`get` and :meth:`set`."""

    def get(self, handles: Any) -> Sequence[float]:
        """The values of the variables of ``handles``, in their order."""

    def set(self, handles: Any, values: Sequence[float]) -> None:
        """Set the variables of ``handles`` to ``values``."""

    def do_step(self, t: float, h: float) -> None:
        """Step from ``t`` by ``h`` [s] (:class:`~orchestrator.core.errors.SimulationError` if refused)."""

    def close(self) -> None:
        """Terminate and free the instance (safe after any failure)."""


@runtime_checkable
class Backend(Protocol):
    """Makes :class:`ComponentInstance` objects of a system's instances."""

    name: str
    """``"fmu"`` or ``"in-process"``, as the command line says it."""

    def instantiate(self, instance: Instance) -> ComponentInstance:
        """A new instance of ``instance``'s component type, its parameters not yet set."""

    def close(self) -> None:
        """Release what the backend holds for its instances (after they are closed)."""


__all__ = ["Backend", "ComponentInstance"]
