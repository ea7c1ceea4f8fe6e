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
        """Set parameters, before :meth:`enter_initialization`.

        Parameters
        ----------
        values : dict[str, Any]
            Parameter name -> value: SI floats, or a string or integer where the parameter is one.
        """

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        """Set up the experiment and enter initialisation mode.

        Parameters
        ----------
        start_time, stop_time : float
            The experiment's start and stop time [s].
        """

    def calculated(self, name: str) -> float:
        """A calculated parameter's value, in initialisation mode.

        Parameters
        ----------
        name : str
            The calculated parameter, e.g. a line's ``wave_travel_time`` or ``communication_step``.

        Returns
        -------
        float
            Its value, SI; it may be NaN for non-physical parameters (:meth:`initialize` says which).
        """

    def initialize(self) -> None:
        """Leave initialisation mode.

        Raises
        ------
        ~orchestrator.core.errors.InitializationFailed
            If a parameter is rejected, with every reason the component gives.
        """

    def handles(self, names: Sequence[str]) -> Any:
        """Handles of variables for :meth:`get` and :meth:`set`, made once before the run.

        Parameters
        ----------
        names : sequence of str
            Variable names (``A.p``, ``x``), as the model description has them.

        Returns
        -------
        Any
            Whatever :meth:`get` and :meth:`set` take, for these variables in this order.
        """

    def get(self, handles: Any) -> Sequence[float]:
        """The values of variables.

        Parameters
        ----------
        handles : Any
            What :meth:`handles` returned for them.

        Returns
        -------
        sequence of float
            Their values in the order of ``handles``, SI.

        Raises
        ------
        ~orchestrator.core.errors.SimulationError
            If the component cannot give them.
        """

    def set(self, handles: Any, values: Sequence[float]) -> None:
        """Set variables (inputs; before initialisation ends, start values).

        Parameters
        ----------
        handles : Any
            What :meth:`handles` returned for them.
        values : sequence of float
            Their new values in the order of ``handles``, SI.

        Raises
        ------
        ~orchestrator.core.errors.SimulationError
            If the component refuses them.
        """

    def do_step(self, t: float, h: float) -> None:
        """Step from one communication point to the next.

        Parameters
        ----------
        t : float
            The communication point stepped from, ``t0 + n*h`` [s].
        h : float
            The communication step [s].

        Raises
        ------
        ~orchestrator.core.errors.SimulationError
            If the component refuses the step.
        """

    def close(self) -> None:
        """Terminate and free the instance (safe after any failure)."""


@runtime_checkable
class Backend(Protocol):
    """Makes :class:`ComponentInstance` objects of a system's instances."""

    name: str
    """``"fmu"`` or ``"in-process"``, as the command line says it."""

    def instantiate(self, instance: Instance) -> ComponentInstance:
        """A new instance of a component type.

        Parameters
        ----------
        instance : Instance
            The system's instance: its name and component type.

        Returns
        -------
        ComponentInstance
            The instance, its parameters not yet set.

        Raises
        ------
        ~orchestrator.core.errors.SimulationError
            If the component cannot be instantiated.
        """

    def close(self) -> None:
        """Release what the backend holds for its instances (after they are closed)."""


__all__ = ["Backend", "ComponentInstance"]
