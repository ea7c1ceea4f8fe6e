"""The system graph: a scenario resolved against the component types.

:func:`resolve` turns a structurally valid :class:`~orchestrator.core.schema.Scenario` into a
:class:`System`: instances with every parameter in SI, connections expanded into plain
variable links (a TLM connection is four: ``p``, ``q`` from the Q-type to the C-type port,
``c``, ``Zc`` back; DESIGN section 2), the recorded variables, and the exchange stages the
master follows at each communication point. It reports every problem at once:

- unknown component types, instances, ports, variables and parameters (with the valid names);
- values that are not numbers or quantities of the right dimension (pint);
- connections between two C-type or two Q-type ports, between a port and a signal, between two
  outputs or two inputs, or of signals with different units; a port or input connected twice;
- a TLM port left unconnected (but an optional one: a valve's P, T); an algebraic loop; a start,
  stop or step time that makes no sense.

Exchange stages: an output that feeds through from an input (a one-section line's ``c``) can be
read only after that input is set. Stage 0 carries the links from outputs without such
dependencies (every Q-type output), stage 1 those that depend on stage-0 inputs, and so on; the
master runs the stages in order, then steps every FMU from the same values (Jacobi).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from .catalog import Catalog, ComponentType
from .errors import Location, Problem, ScenarioError
from .reading import choices_text, suggest
from .scenario import DEFAULT_MAX_STEPS, Changes, Scenario, Value
from .units import MAX_MAGNITUDE, Unit, UnitProblem, short_repr, templated, to_si
from .wiring import WAVE_VARIABLES, Link, connections, signal_units, split_ref, stages

SECONDS = Unit("s", (("s", 1),))
FMI_INTEGER = (-2**31, 2**31 - 1)


def resolved_unit(t: ComponentType, variable: str, signal_unit: Unit | None) -> Unit | None:
    """A variable's unit: its declared one, or for a "1" with a unit template (``[A/M]``) the
    template with M the instance's signal unit, once that is known.

    Parameters
    ----------
    t : ComponentType
    variable : str
        One of ``t``'s variables.
    signal_unit : Unit or None
        The instance's signal unit M, ``None`` while unknown (or for a component that has none).

    Returns
    -------
    Unit or None
        ``None`` for a variable that declares no unit.
    """
    template = t.unit_template(variable)
    if template and signal_unit is not None:
        return templated(template, signal_unit)
    return t.variables[variable].unit


@dataclass(frozen=True)
class Instance:
    """One component instance with all its parameters resolved to SI.

    Attributes
    ----------
    name : str
    type : ComponentType
    parameters : dict[str, Any]
        Every parameter: the FMU's start value, or the scenario's converted to SI.
    given : dict[str, Location]
        Where each parameter the scenario gives was written.
    where : Location
        Of the instance in the scenario.
    """

    name: str
    type: ComponentType
    parameters: dict[str, Any]
    given: dict[str, Location]
    where: Location
    signal_unit: Unit | None = None
    """For a unit-generic source: the unit of the inputs it drives."""

    def location_of(self, parameter: str) -> Location:
        """Where ``parameter`` was given, or where the instance was for one the scenario leaves out."""
        return self.given.get(parameter, self.where)

    def unit(self, variable: str) -> Unit | None:
        """The unit of a variable, a templated one in the instance's signal unit (None: it has none)."""
        return resolved_unit(self.type, variable, self.signal_unit)

    def unit_of(self, variable: str) -> str:
        """The unit name of a variable, the driven unit for a unit-generic output.

        Returns
        -------
        str
            ``""`` for a variable without a unit; ``variable`` as :meth:`unit` takes it.
        """
        unit = self.unit(variable)
        return unit.name if unit is not None else ""


@dataclass(frozen=True)
class System:
    """A resolved scenario: what the master runs.

    Make one with :func:`orchestrator.core.runner.load` (a file) or
    :func:`orchestrator.core.runner.from_mapping` (data), and a variant with
    :meth:`with_parameters`.

    Attributes
    ----------
    scenario : Scenario
        As checked (its values as written, with their places).
    instances : dict[str, Instance]
    links : tuple of Link
        Every connection's variable links.
    stages : tuple of tuple of Link
        The links in exchange stages, in the order the master runs them.
    record : tuple of (str, str)
        The recorded ``(instance, variable)`` pairs.
    start_time, stop_time : float
        The experiment's times [s].
    """

    scenario: Scenario
    instances: dict[str, Instance]
    links: tuple[Link, ...]
    stages: tuple[tuple[Link, ...], ...]
    record: tuple[tuple[str, str], ...]
    start_time: float
    stop_time: float
    step: float | None
    """The step the scenario asks for, or ``None`` for ``auto``."""
    output_interval: float | None = None
    """Record every ``round(output_interval / step)``-th communication point (``None``: every one)."""
    max_steps: int = DEFAULT_MAX_STEPS
    """The most communication steps the run may take (the master refuses a longer one)."""
    catalog: Catalog | None = field(default=None, repr=False, compare=False)
    """The component types the system was resolved against (for :meth:`with_parameters`)."""

    def recording(self, refs) -> "System":
        """The same system recording ``refs`` too.

        Parameters
        ----------
        refs : iterable of (str, str)
            ``(instance, variable)`` pairs; those recorded already are not recorded twice.

        Returns
        -------
        System
            ``self`` if nothing is added.
        """
        extra = tuple(r for r in map(tuple, refs) if r not in self.record)
        return dataclasses.replace(self, record=self.record + extra) if extra else self

    def with_parameters(self, changes: Changes) -> "System":
        """The same system with some parameters (or top-level settings) changed.

        Parameters
        ----------
        changes : Changes
            ``{"line_a.length": 2.54, ("pid", "Kp"): 5.0, "stop_time": "0.5 s"}`` or the same as
            pairs (:data:`orchestrator.core.schema.Changes`): numbers in SI or quantities with a
            unit, checked and converted exactly as the scenario's own values are.

        Returns
        -------
        System
            A new system recording what this one records; this one is unchanged.

        Raises
        ------
        ScenarioError
            Listing every change that names nothing or whose value is wrong, with where it came from.
        """
        changed = resolve(self.scenario.with_changes(changes), self.catalog)
        return dataclasses.replace(changed, record=self.record)


def resolve(scenario: Scenario, catalog: Catalog) -> System:
    """Resolve ``scenario`` against ``catalog``.

    Parameters
    ----------
    scenario : Scenario
        A structurally checked scenario (:mod:`orchestrator.core.schema`).
    catalog : Catalog
        The component types (:func:`orchestrator.core.runner.catalog`).

    Returns
    -------
    System

    Raises
    ------
    ScenarioError
        Listing every problem, each where it was written.
    """
    problems: list[Problem] = []
    types: dict[str, ComponentType] = {}
    for name, spec in scenario.components.items():
        if spec.type in catalog:
            types[name] = catalog[spec.type]
        elif spec.type:
            problems.append(Problem(spec.type_where, f"unknown component type {spec.type!r}"
                                                     f"{suggest(spec.type, list(catalog.types))}; "
                                                     f"types in {catalog.folder}: "
                                                     f"{choices_text(sorted(catalog.types))}"))
    broken: set[str] = set()
    links, port_uses = connections(scenario, types, problems, broken)
    for name, t in types.items():
        for port in t.ports:
            if (name, port) not in port_uses and port not in t.optional_ports:
                problems.append(Problem(scenario.components[name].where,
                                        f"port {port} of {name} ({t.name}) is not connected; every hydraulic port "
                                        f"needs exactly one connection (ports of {t.name}: {choices_text(t.ports)}"
                                        + "".join(f"; {o} optional" for o in t.optional_ports) + ")"))
    units = signal_units(scenario, types, links, problems)
    instances = {name: _instance(name, t, scenario.components[name], units.get(name), broken, problems)
                 for name, t in types.items()}
    start, stop, step, output_interval, max_steps = _times(scenario, problems)
    record = _record(scenario, types, problems, port_uses)
    exchange = stages(links, types, problems) if not problems else ()
    if problems:
        raise ScenarioError(problems)
    return System(scenario, instances, tuple(links), exchange, record, start, stop, step, output_interval, max_steps,
                  catalog)


def _instance(name: str, t: ComponentType, spec, signal_unit: Unit | None, broken: set[str],
              problems: list[Problem]) -> Instance:
    """An instance with its parameters in SI: the FMU's start values and the scenario's, checked."""
    params = {p: t.variables[p].start for p in t.parameters}
    given = {}
    for pname, value in spec.parameters.items():
        if pname not in t.variables or t.variables[pname].causality != "parameter":
            problems.append(Problem(value.where, f"{t.name} has no parameter {pname!r}"
                                                 f"{suggest(pname, t.parameters)}; parameters: "
                                                 f"{choices_text(t.parameters)}"))
            continue
        # An instance in a wrong connection has no signal unit to follow: its templated values
        # are not reported again.
        converted = _convert(t, pname, value, signal_unit, [] if name in broken else problems)
        if converted is not None:
            params[pname] = converted
            given[pname] = value.where
    if t.is_line and params.get("sections", 1) < 0:
        problems.append(Problem(given.get("sections", spec.where),
                                f"sections = {params['sections']} must be >= 0 (0: chosen from the step)"))
    for pname in given:
        if t.is_line and pname == "sections" and params[pname] <= 0:
            continue  # 0: chosen from the step, reported above if negative
        problem = _outside_bounds(name, t, pname, params[pname])
        if problem:
            problems.append(Problem(given[pname], problem))
    return Instance(name, t, params, given, spec.where, signal_unit)


def _times(scenario: Scenario, problems: list[Problem]):
    """Start, stop, step (None for ``auto``), output interval (or None) and the most steps, checked."""
    start = _time(scenario.start_time, problems, "start_time")
    stop = _time(scenario.stop_time, problems, "stop_time")
    if start is not None and stop is not None and not stop > start:
        what = "positive" if start == 0 else f"after start_time = {start:g} s"
        problems.append(Problem(scenario.stop_time.where, f"stop_time = {stop:g} s must be {what}"))
    step = None
    if scenario.step.raw != "auto":
        step = _time(scenario.step, problems, "step", hint="'auto' or a time such as '57 us'")
        if step is not None and not step > 0:
            problems.append(Problem(scenario.step.where, f"step = {step:g} s must be > 0 (or 'auto')"))
            step = None
    output_interval = None
    if scenario.output_interval is not None:
        output_interval = _time(scenario.output_interval, problems, "output_interval", hint="a time such as '1 ms'")
        if output_interval is not None and not output_interval > 0:
            problems.append(Problem(scenario.output_interval.where, f"output_interval = {output_interval:g} s must "
                                                                     f"be > 0"))
            output_interval = None
    max_steps = DEFAULT_MAX_STEPS if scenario.max_steps is None else _count(scenario.max_steps, problems)
    return start, stop, step, output_interval, max_steps


def _count(value: Value, problems: list[Problem]) -> int:
    """``max_steps``: a whole number >= 1 (``1e8`` and ``"1e8"`` too)."""
    raw = value.raw
    try:
        number = float(raw) if isinstance(raw, (int, float, str)) and not isinstance(raw, bool) else math.nan
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and number >= 1 and number == int(number) and number <= MAX_MAGNITUDE):
        problems.append(Problem(value.where, f"max_steps = {raw!r} must be a whole number of steps, >= 1"))
        return DEFAULT_MAX_STEPS
    return int(number)


def _outside_bounds(name: str, t: ComponentType, pname: str, value) -> str | None:
    """The FMU's message for a value outside the ``min``/``max`` its model description declares
    (found here, before the FMU allocates anything: a line of 10^8 sections)."""
    v = t.variables[pname]
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None
    for limit, below, sign in ((v.minimum, True, ">="), (v.maximum, False, "<=")):
        if limit is not None and (value < limit if below else value > limit):
            unit = f" {v.unit.name}" if v.unit is not None and v.unit.name not in ("", "1") else ""
            shown = str(value) if isinstance(value, int) else f"{value:g}"
            return f"{name} ({t.name}) rejects {pname} = {shown}{unit}: must be {sign} {limit:g}"
    return None


def _convert(t: ComponentType, pname: str, value: Value, signal_unit: Unit | None, problems: list[Problem]):
    v = t.variables[pname]
    raw = value.raw
    if v.type == "Real":
        unit = resolved_unit(t, pname, signal_unit) or Unit("1")
        template = t.unit_template(pname)
        try:
            return to_si(raw, unit)
        except UnitProblem as e:
            hint = ""
            if template and signal_unit is None:
                hint = (" (this source drives no input with a unit, so its values are plain numbers)" if t.unit_generic
                        else f" (its unit is {template}, M being the unit of the measurement, but nothing with a unit "
                             f"is connected to {t.name}'s inputs, so its values are plain numbers)")
            problems.append(Problem(value.where, f"{e}{hint}"))
    elif v.items:  # a choice, kept by name: the FMU backend sets its number
        if isinstance(raw, str) and raw in v.items:
            return raw
        problems.append(Problem(value.where, f"{short_repr(raw)}: must be one of {', '.join(map(repr, v.items))}"))
    elif v.type == "Integer":
        if isinstance(raw, int) and not isinstance(raw, bool):
            if FMI_INTEGER[0] <= raw <= FMI_INTEGER[1]:
                return raw
            problems.append(Problem(value.where, f"{raw} is outside the range of an FMI Integer "
                                                 f"({FMI_INTEGER[0]} to {FMI_INTEGER[1]})"))
            return None
        problems.append(Problem(value.where, f"{short_repr(raw)} is not a whole number"))
    elif v.type == "Boolean":
        if isinstance(raw, bool):
            return raw
        problems.append(Problem(value.where, f"{short_repr(raw)} is not true or false"))
    elif v.type == "String":
        if isinstance(raw, str):
            return raw
        problems.append(Problem(value.where, f"{short_repr(raw)} is not text: {v.description}"))
    return None


def _time(value: Value, problems: list[Problem], key: str, hint: str = "a time such as '0.3 s'") -> float | None:
    try:
        return to_si(value.raw, SECONDS)
    except UnitProblem as e:
        problems.append(Problem(value.where, f"{e}; {key} is {hint}"))
        return None


def _record(scenario: Scenario, types: dict[str, ComponentType], problems: list[Problem], port_uses):
    if scenario.record is None:  # every output but the waves and those of an optional port left unconnected
        refs = []
        for name, t in types.items():
            refs += [(name, v) for v in t.outputs if (v.rpartition(".")[2] not in WAVE_VARIABLES
                                                       or t.port_of(v) is None)
                     and (t.port_of(v) not in t.optional_ports or (name, t.port_of(v)) in port_uses)]
        return tuple(refs)
    refs = []
    for value in scenario.record:
        instance, variable = split_ref(value.raw)
        if instance not in scenario.components:
            problems.append(Problem(value.where, f"{value.raw!r}: no component {instance!r} in the scenario"
                                                 f"{suggest(instance, scenario.components)}; components: "
                                                 f"{choices_text(scenario.components)}"))
            continue
        t = types.get(instance)
        if t is None:
            continue
        recordable = t.inputs + t.outputs
        if variable not in recordable:
            problems.append(Problem(value.where, f"{value.raw!r}: {instance} ({t.name}) has no input or output "
                                                 f"{variable!r}{suggest(variable, recordable)}; variables: "
                                                 f"{choices_text(recordable)}"))
            continue
        if (instance, variable) in refs:
            problems.append(Problem(value.where, f"{value.raw!r} is recorded twice"))
            continue
        refs.append((instance, variable))
    return tuple(refs)


