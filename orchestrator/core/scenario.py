"""What a scenario is once its structure is checked: :class:`Scenario` and its parts, each value with
where it was written, and typed changes of it (:meth:`Scenario.with_changes`).

:mod:`orchestrator.core.schema` makes a scenario from a file, text or a mapping;
:mod:`orchestrator.core.system` resolves it against the component types.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import Location, Problem, ScenarioError
from .reading import choices_text, suggest

SETTABLE_KEYS = ("start_time", "stop_time", "step", "output_interval", "max_steps")
"""Top-level keys ``--set KEY=VALUE`` may change."""
DEFAULT_MAX_STEPS = 5_000_000
"""The longest run (in communication steps) a scenario takes unless it says ``max_steps``:
about ten minutes of the servo system through the FMUs."""


@dataclass(frozen=True)
class Value:
    """A value as written (a number, or a string such as ``"10 in"``), with where it was.

    Attributes
    ----------
    raw : Any
        As YAML read it (or as a mapping or a change gave it), not yet converted to SI.
    where : Location
    """

    raw: Any
    where: Location


@dataclass(frozen=True)
class ComponentSpec:
    """A component instance as the scenario writes it.

    Attributes
    ----------
    name : str
        The instance name (an identifier).
    type : str
        The component type (an FMU model name); ``""`` if missing (reported already).
    parameters : dict[str, Value]
        Parameter name -> its value as written.
    where : Location
        Of the instance's key.
    type_where : Location
        Of its ``type``.
    """

    name: str
    type: str
    parameters: dict[str, Value]
    where: Location
    type_where: Location


@dataclass(frozen=True)
class ConnectionSpec:
    """A connection as the scenario writes it: two ports, or an output and an input.

    Attributes
    ----------
    ends : tuple of (str, str)
        ``("valve.A", "line_a.a")``, ``("signal.y", "valve.i")``.
    where : Location
    """

    ends: tuple[str, str]
    where: Location


Changes = Mapping[Any, Any] | Iterable[tuple[Any, Any]]
"""Changes of a scenario: ``{"line_a.length": 2.54, ("valve", "supply_pressure"): "500 psi",
"stop_time": 0.5}``, or the same as ``(target, value)`` pairs. A target is ``"instance.parameter"``,
an ``(instance, parameter)`` pair or a top-level setting (:data:`SETTABLE_KEYS`); a value is a
number in SI, a quantity such as ``"10 in"``, or a :class:`Value` that says where it came from."""


@dataclass(frozen=True)
class Scenario:
    """A scenario as written, checked for structure (not yet against the components).

    Attributes
    ----------
    path : Path
        The file, or the ``source`` that names a scenario from text or a mapping.
    description : str
    start_time, stop_time : Value
        Times as written (``"1 s"``); SI once resolved.
    step : Value
        ``"auto"`` or a time as written.
    components : dict[str, ComponentSpec]
        By instance name.
    connections : tuple of ConnectionSpec
    record : tuple of Value or None
        The ``instance.variable`` names to record; ``None``: the default (see
        :mod:`orchestrator.core.system`).
    text : str
        The YAML text, for ``run.json`` (empty for a mapping).
    output_interval, max_steps : Value or None
        As written, if given.
    """

    path: Path
    description: str
    start_time: Value
    stop_time: Value
    step: Value
    components: dict[str, ComponentSpec]
    connections: tuple[ConnectionSpec, ...]
    record: tuple[Value, ...] | None
    text: str = field(repr=False, default="")
    overrides: tuple[str, ...] = ()
    """The changes made to the scenario as written, as text (``--set`` options, a sweep's point)."""
    plant: "Plant | None" = None
    """An optional model of a control loop's plant (``orchestrate vss-check`` uses it)."""
    output_interval: Value | None = None
    max_steps: Value | None = None

    def with_changes(self, changes: Changes) -> "Scenario":
        """The same scenario with some parameters or settings changed.

        Parameters
        ----------
        changes : Changes
            What to change (see :data:`Changes`); each change is added to :attr:`overrides` as
            ``"target=value"``.

        Returns
        -------
        Scenario
            A new scenario; this one is unchanged. Its values are checked when it is resolved
            (:func:`orchestrator.core.system.resolve`), as the file's own.

        Raises
        ------
        ScenarioError
            Listing every target that is neither a setting nor a parameter of an instance.
        """
        problems: list[Problem] = []
        settings, components, texts = {}, dict(self.components), []
        for target, value in (changes.items() if isinstance(changes, Mapping) else changes):
            target = target if isinstance(target, str) else ".".join(target)
            text = f"{target}={value_text(value.raw if isinstance(value, Value) else value)}"
            if not isinstance(value, Value):
                value = Value(value, Location("changes", None, text))
            texts.append(text)
            if target in SETTABLE_KEYS:
                settings[target] = value
            else:
                change_parameter(components, target, value, problems)
        if problems:
            raise ScenarioError(problems)
        return dataclasses.replace(self, components=components, overrides=self.overrides + tuple(texts), **settings)


@dataclass(frozen=True)
class Plant:
    """A transfer function from the valve current [A] to the measured variable, SI.

    Attributes
    ----------
    numerator, denominator : tuple of float
        The coefficients, highest power of ``s`` first.
    where : Location
    """

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    where: Location


def value_text(value) -> str:
    """A change's value as text: a quantity as written, a number as Python writes it.

    Parameters
    ----------
    value : object
        A number, a string (``"10 in"``) or another value as YAML reads it.

    Returns
    -------
    str
        ``value`` itself if it is a string, else ``repr(value)``.
    """
    return value if isinstance(value, str) else repr(value)


def change_parameter(components: dict[str, ComponentSpec], target: str, value: Value,
                     problems: list[Problem], malformed: bool = False) -> None:
    """Set ``instance.parameter`` (``target``) to ``value`` in ``components`` (a new spec for the
    instance; the old one is unchanged), or note why not.

    Parameters
    ----------
    components : dict[str, ComponentSpec]
        Changed in place.
    target : str
        ``"instance.parameter"``; whether the parameter exists is checked on resolving.
    value : Value
        The new value, with where the change was given.
    problems : list of Problem
        Gets a problem if ``target`` is malformed or names no instance.
    malformed : bool, optional
        The change was malformed already (no ``=`` or no value): only note it.
    """
    instance, dot, pname = target.partition(".")
    if malformed or not dot or not instance or not pname:
        problems.append(Problem(value.where, f"expected INSTANCE.PARAMETER=VALUE, e.g. line_a.length='100 in', or "
                                             f"KEY=VALUE for one of {choices_text(SETTABLE_KEYS)}"
                                             f"{suggest(target, SETTABLE_KEYS) if not dot else ''}"))
        return
    if instance not in components:
        guess = suggest(instance, components)
        problems.append(Problem(value.where, f"no component {instance!r} in the scenario{guess}; components: "
                                             f"{choices_text(components)}"))
        return
    spec = components[instance]
    components[instance] = dataclasses.replace(spec, parameters={**spec.parameters, pname: value})
