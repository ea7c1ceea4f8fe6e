"""Running component instances in-process from ``models``, with the FMUs' interface.

The same master and the same coupling as :mod:`orchestrator.core.fmu_backend`, without FMI: each
instance is the ``models`` component of the same name, its variables found by the same names.
It exists to show that the FMI layer adds nothing (a test runs a scenario both ways and
compares), and as the reference the benchmark measures the FMI cost against.
"""

from __future__ import annotations

from typing import Any

from models import COMPONENTS, ParameterError, StepError
from models.host import ModelHost

from .errors import InitializationFailed, SimulationError
from .system import Instance


class InProcessBackend:
    """Creates :class:`InProcessInstance` objects (a :class:`~orchestrator.core.backend.Backend`)."""

    name = "in-process"

    def instantiate(self, instance: Instance) -> "InProcessInstance":
        """The ``models`` component named like ``instance``'s component type, behind the instance interface.

        Parameters
        ----------
        instance : Instance
            The system's instance; its type's name is looked up in ``models.COMPONENTS``.

        Returns
        -------
        InProcessInstance

        Raises
        ------
        SimulationError
            If ``models`` has no component of that name.
        """
        if instance.type.name not in COMPONENTS:
            raise SimulationError(instance.name, None, f"{instance.type.name} has no in-process model "
                                                       f"(models: {', '.join(COMPONENTS)})")
        return InProcessInstance(instance)

    def close(self) -> None:
        """Nothing to release: each instance holds its own model."""
        pass


class InProcessInstance:
    """One ``models`` component behind the instance interface, its life cycle the FMU slave's
    (:class:`models.host.ModelHost`, which both wrap).

    Each variable's handle is the model attribute that holds it; the model is built from the
    parameters when :meth:`initialize` has every one.

    Parameters
    ----------
    instance : Instance
        The system's instance (a type in ``models.COMPONENTS``).

    Attributes
    ----------
    name : str
        The instance's name in the scenario.
    log : list of str
        Always empty: the models log nothing but their :attr:`warnings`.
    """

    def __init__(self, instance: Instance):
        self.name = instance.name
        self.log: list[str] = []
        cls = COMPONENTS[instance.type.name]
        self._host = ModelHost(cls)
        self._attrs = {v.name: v.attr for v in cls.INPUTS + cls.OUTPUTS}

    def set_parameters(self, values: dict[str, Any]) -> None:
        """Note parameter values for the model :meth:`initialize` builds (later values win).

        Parameters
        ----------
        values : dict[str, Any]
            Field of the component's ``Parameters`` -> its value, SI.
        """
        self._host.values.update(values)

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        """Note the times the model starts and stops at, as an FMU's ``fmi2SetupExperiment``.

        Parameters
        ----------
        start_time : float
            The model's start time [s].
        stop_time : float
            The experiment's stop time [s] (:attr:`models.host.ModelHost.stop_time`).
        """
        self._host.start_time, self._host.stop_time = start_time, stop_time

    def calculated(self, name: str) -> float:
        """A calculated parameter, as the ``Parameters`` class computes it from the values noted.

        Parameters
        ----------
        name : str
            The ``Parameters`` attribute (``wave_travel_time``, ``communication_step``).

        Returns
        -------
        float
            Its value, SI; NaN for non-physical parameters (:meth:`initialize` says which).
        """
        return self._host.calculated(name)  # NaN for non-physical parameters: initialize() says which

    def initialize(self) -> None:
        """Build and start the model from the parameters, with the inputs set before.

        Raises
        ------
        InitializationFailed
            With each of the ``ParameterError``'s problems, located by parameter name.
        """
        host = self._host
        try:
            host.restart(host.parameters())
        except ParameterError as e:
            raise InitializationFailed([(p.name, str(p)) for p in e.problems]) from None
        host.started = True

    def handles(self, names: list[str]) -> list[str]:
        """The model attributes that hold some variables.

        Parameters
        ----------
        names : list of str
            Variable names as the FMU has them (``A.p``).

        Returns
        -------
        list of str
            The attributes (``p_A``), which :meth:`get` and :meth:`set` take.
        """
        return [self._attrs[name] for name in names]

    def get(self, attrs: list[str]) -> list[float]:
        """The model's values of some attributes.

        Parameters
        ----------
        attrs : list of str
            From :meth:`handles`.

        Returns
        -------
        list of float
            In the order of ``attrs``, SI.
        """
        model = self._host.model
        return [float(getattr(model, a)) for a in attrs]

    def set(self, attrs: list[str], values) -> None:
        """Set the attributes ``attrs`` (from :meth:`handles`) to ``values``, SI.

        Before :meth:`initialize` the values are held for the model it builds.

        Parameters
        ----------
        attrs : list of str
        values : sequence of float
            In the order of ``attrs``.
        """
        host = self._host
        if not host.started:
            for a, value in zip(attrs, values):
                host.set_input(a, value)
            return
        model = host.model
        for a, value in zip(attrs, values):
            setattr(model, a, value)

    def do_step(self, t: float, h: float) -> None:
        """Step the model from ``t`` by ``h`` [s].

        Raises
        ------
        SimulationError
            If the model raises ``StepError``, at time ``t``.
        """
        try:
            self._host.step(t, h)
        except StepError as e:
            raise SimulationError(self.name, t, str(e)) from None

    def kernel(self):
        """The model's compiled kernel for the master's compiled loop, or ``None``
        (:meth:`models.interface.Model.kernel`)."""
        return self._host.kernel() if self._host is not None else None

    def after_kernel(self, code: int, t: float, h: float) -> None:
        """What the kernel left to Python at the step from ``t`` by ``h`` [s] (its ``code``).

        Raises
        ------
        SimulationError
            If the model raises ``StepError``, at time ``t``.
        """
        try:
            self._host.after_kernel(code, t, h)
        except StepError as e:
            raise SimulationError(self.name, t, str(e)) from None

    @property
    def warnings(self) -> list[str]:
        """What the model noted (a pressure below vacuum), as the FMU logs it."""
        return list(self._host.model.warnings) if self._host is not None else []

    def close(self) -> None:
        """Drop the model (safe at any point)."""
        self._host = None
