"""The scenario file: its schema, in one place, and loading with every problem located.

A scenario is YAML (read with PyYAML's safe loader only)::

    description: Appendix H pulse test, 10-inch lines      # optional
    stop_time: 1 s                                         # required, > 0
    start_time: 0 s                                        # optional (default 0)
    step: auto                                             # or a time, e.g. "57 us"
    components:                                            # instance name -> component
      valve:
        type: Servovalve                                   # an FMU in build/fmus
        parameters: {supply_pressure: 500 psi}             # values with units, or SI numbers
      line_a: {type: Line, parameters: {length: 10 in}}
      ...
    connections:                                           # pairs of ports or signals
      - [signal.y, valve.i]                                # output -> input
      - [valve.A, line_a.a]                                # a Q-type and a C-type port
    record: [valve.i, cylinder.v, cylinder.x]              # optional; default: see system.py
    output_interval: 1 ms                                  # optional: record every n-th step
    max_steps: 5000000                                     # optional: the longest run allowed
    plant: {numerator: [1.45e6], denominator: [1, 35, 4.69e5]}  # optional: for vss-check

Unknown keys are errors (with the valid ones and a guess), so a typo never passes silently.
``--set KEY=VALUE`` changes a top-level setting (``stop_time``, ``step``, ``output_interval``,
``max_steps``, ``start_time``), ``--set INSTANCE.PARAM=VALUE`` a parameter.

A scenario comes from a file (:func:`load_scenario`), from YAML text (:func:`scenario_from_text`)
or from a mapping built in Python (:func:`scenario_from_mapping`), all checked alike; a checked
scenario with some values changed is :meth:`Scenario.with_changes` (numbers in SI or quantities
such as ``"10 in"``, never text parsed again). Reading is bounded in time and memory whatever the
file holds (:mod:`orchestrator.core.reading`); a description is at most :data:`MAX_DESCRIPTION`
characters.
This module checks structure and types; :mod:`orchestrator.core.system` checks the contents against
the component types (names, ports, units, connectivity). Both report through
:class:`~orchestrator.core.errors.ScenarioError`, all problems at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import yaml

from .errors import Location, Problem, ScenarioError
from .output import name_problem
from .reading import choices_text, line_of, parse_yaml, read_yaml, unknown_keys
from .scenario import (DEFAULT_MAX_STEPS, SETTABLE_KEYS, Changes, ComponentSpec, ConnectionSpec, Plant, Scenario,
                       Value, change_parameter, value_text)

__all__ = ["COMPONENT_KEYS", "DEFAULT_MAX_STEPS", "MAX_DESCRIPTION", "SETTABLE_KEYS", "TOP_LEVEL_KEYS", "Changes",
           "ComponentSpec", "ConnectionSpec", "Override", "Plant", "Scenario", "Value", "load_scenario",
           "scenario_from_mapping", "scenario_from_text", "value_text"]

TOP_LEVEL_KEYS = ("description", "start_time", "stop_time", "step", "output_interval", "max_steps", "components",
                  "connections", "record", "plant")
COMPONENT_KEYS = ("type", "parameters", "description")
MAX_DESCRIPTION = 2000


class Override(str):
    """An ``INSTANCE.PARAM=VALUE`` (or ``KEY=VALUE``) change as text, with where it was given
    (``--set``, a ``--grid`` axis, a sweep or comparison file's line).

    A ``str`` that keeps its place when it is pickled.

    Parameters
    ----------
    text : str
        The change.
    where : Location, optional
        Where it was given (default: ``--set``, the change itself as the key path).

    Attributes
    ----------
    where : Location
    """

    where: Location

    def __new__(cls, text: str, where: Location | None = None) -> "Override":
        obj = super().__new__(cls, text)
        obj.where = where if where is not None else Location("--set", None, str(text))
        return obj

    def __reduce__(self):
        return (Override, (str(self), self.where))


def load_scenario(path: str | Path, overrides: list[str] = ()) -> Scenario:
    """Read and structurally check the scenario file at ``path``.

    Parameters
    ----------
    path : str or Path
        The scenario file (YAML).
    overrides : list of str
        ``--set`` changes as text, ``"INSTANCE.PARAM=VALUE"`` or ``"KEY=VALUE"`` (an
        :class:`Override` says where it was given).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Listing every problem, each with file, line and key.
    """
    path = Path(path)
    data, problems, text = read_yaml(path, "scenario")
    return _scenario(data, problems, overrides, path, text)


def scenario_from_text(text: str, source: str = "<scenario>", overrides: list[str] = ()) -> Scenario:
    """A scenario from YAML ``text``, checked as :func:`load_scenario` checks a file's.

    Parameters
    ----------
    text : str
        The YAML.
    source : str, optional
        Names it in the messages (and is its :attr:`Scenario.path`).
    overrides : list of str, optional
        Changes as text, as :func:`load_scenario` takes them.

    Returns
    -------
    Scenario
        Its :attr:`Scenario.text` is ``text``.

    Raises
    ------
    ScenarioError
        Listing every problem, each with line and key.
    """
    data, problems = parse_yaml(text, source)
    return _scenario(data, problems, overrides, Path(source), text)


def scenario_from_mapping(data: Mapping, source: str = "<scenario>", overrides: list[str] = ()) -> Scenario:
    """A scenario from a mapping built in Python, checked as :func:`load_scenario` checks a file's.

    Parameters
    ----------
    data : Mapping
        The keys and values a scenario file has (numbers in SI or quantities such as ``"10 in"``).
    source : str, optional
        Names it in the messages (which have no line) and is its :attr:`Scenario.path`.
    overrides : list of str, optional
        Changes as text, as :func:`load_scenario` takes them.

    Returns
    -------
    Scenario
        With an empty :attr:`Scenario.text`.

    Raises
    ------
    ScenarioError
        Listing every problem, each at its key path.
    """
    return _scenario(data, [], overrides, Path(source), "")


class _Reader:
    """The source and the problems found so far, while a scenario is built."""

    def __init__(self, source: str, problems: list[Problem]):
        self.source, self.problems = source, problems

    def at(self, line, key_path) -> Location:
        return Location(self.source, line, key_path)

    def problem(self, line, key_path, message: str) -> None:
        self.problems.append(Problem(self.at(line, key_path), message))


def _scenario(data, problems: list[Problem], overrides, path: Path, text: str) -> Scenario:
    """Check ``data`` (a file's, text's or mapping's) and build the scenario, with ``overrides``."""
    r = _Reader(str(path), problems)
    if not isinstance(data, dict):
        raise ScenarioError(problems + [Problem(r.at(1, ""), "a scenario is a mapping with the keys "
                                                             + choices_text(TOP_LEVEL_KEYS))])
    problems.extend(unknown_keys(data, TOP_LEVEL_KEYS, r.source))
    changes = [_parse_override(o) for o in overrides]
    settings = {target: value for target, value in changes
                if target in SETTABLE_KEYS and value.raw is not _MALFORMED}

    def setting(key, default=None, optional=False):
        if key in settings:
            return settings[key]
        raw = _required(data, key, r) if key == "stop_time" else data.get(key, default)
        return Value(raw, r.at(line_of(data, key), key)) if raw is not None or not optional else None

    description = _description(data, r)
    stop, start, step = setting("stop_time"), setting("start_time", 0.0), setting("step", "auto")
    output_interval, max_steps = setting("output_interval", optional=True), setting("max_steps", optional=True)
    components = _components(_required(data, "components", r), data, r)
    connections = _connections(_required(data, "connections", r), data, r)
    record, plant = _record(data, r), _plant(data, r)
    for target, value in changes:
        if target not in settings or value.raw is _MALFORMED:
            change_parameter(components, target, value, problems, malformed=value.raw is _MALFORMED)
    if problems:
        raise ScenarioError(problems)
    return Scenario(path, description, start, stop, step, components, tuple(connections), record, text,
                    tuple(overrides), plant, output_interval, max_steps)


def _required(data, key, r: _Reader):
    if key not in data or data[key] is None:
        r.problem(line_of(data, key) or 1, key, "missing: the scenario must give " + key)
        return None
    return data[key]


def _description(data, r: _Reader) -> str:
    description = data.get("description") or ""
    if not isinstance(description, str):
        r.problem(line_of(data, "description"), "description", "must be text")
        return ""
    if len(description) > MAX_DESCRIPTION:
        r.problem(line_of(data, "description"), "description",
                  f"is {len(description)} characters long; a description is at most {MAX_DESCRIPTION} "
                  f"(put longer notes in YAML comments)")
        return description[:MAX_DESCRIPTION]
    return description


def _components(raw, data, r: _Reader) -> dict[str, ComponentSpec]:
    components: dict[str, ComponentSpec] = {}
    if raw is not None and not isinstance(raw, dict):
        r.problem(line_of(data, "components"), "components",
                  "must map instance names to components, e.g. 'valve: {type: Servovalve}'")
    elif raw is not None:
        for name, spec in raw.items():
            component = _component(name, spec, line_of(raw, name), r)
            if component is not None:
                components[name] = component
    return components


def _component(name, spec, line, r: _Reader) -> ComponentSpec | None:
    key_path = f"components.{name}"
    if not isinstance(name, str) or not name.isidentifier():
        r.problem(line, key_path, "an instance name must be an identifier (letters, digits, underscores)")
        return None
    if (why := name_problem(name)) is not None:  # an identifier: only its length can be wrong
        r.problem(line, f"components.{name[:40]}...", f"the instance name {why}")
        return None
    if not isinstance(spec, dict):
        r.problem(line, key_path, "must be a mapping with 'type' and optional 'parameters'")
        return None
    r.problems.extend(unknown_keys(spec, COMPONENT_KEYS, r.source, f"{key_path}."))
    type_name = spec.get("type")
    if not isinstance(type_name, str) or not type_name:
        r.problem(line_of(spec, "type") or line, f"{key_path}.type",
                  "missing: every component needs a 'type' (an FMU model name)")
        type_name = ""
    params: dict[str, Value] = {}
    raw_params = spec.get("parameters") or {}
    if not isinstance(raw_params, dict):
        r.problem(line_of(spec, "parameters"), f"{key_path}.parameters", "must map parameter names to values")
    else:
        for pname, value in raw_params.items():
            where = r.at(line_of(raw_params, pname), f"{key_path}.parameters.{pname}")
            if value is None:
                r.problems.append(Problem(where, "missing value: give the parameter a value or remove it"))
                continue
            params[str(pname)] = Value(value, where)
    return ComponentSpec(name, type_name, params, r.at(line, key_path),
                         r.at(line_of(spec, "type") or line, f"{key_path}.type"))


def _connections(raw, data, r: _Reader) -> list[ConnectionSpec]:
    connections: list[ConnectionSpec] = []
    if raw is not None and not isinstance(raw, list):
        r.problem(line_of(data, "connections"), "connections", "must be a list of pairs, e.g. '- [valve.A, line_a.a]'")
    elif raw is not None:
        for i, item in enumerate(raw):
            where = r.at(line_of(raw, i), f"connections[{i}]")
            if (not isinstance(item, list) or len(item) != 2
                    or not all(isinstance(e, str) and e.count(".") >= 1 for e in item)):
                r.problems.append(Problem(where, f"{item!r} is not a pair of 'instance.port' or 'instance.variable' "
                                                 "names, e.g. [valve.A, line_a.a]"))
                continue
            connections.append(ConnectionSpec((item[0].strip(), item[1].strip()), where))
    return connections


def _record(data, r: _Reader) -> tuple[Value, ...] | None:
    if "record" not in data:
        return None
    raw = data["record"]
    if not isinstance(raw, list) or not all(isinstance(ref, str) for ref in raw):
        r.problem(line_of(data, "record"), "record", "must be a list of 'instance.variable' names")
        return None
    if not raw:
        r.problem(line_of(data, "record"), "record", "is empty, so nothing would be recorded: list the "
                                                     "'instance.variable' names to record, or leave 'record' out "
                                                     "to record every output")
        return None
    return tuple(Value(ref.strip(), r.at(line_of(raw, i), f"record[{i}]")) for i, ref in enumerate(raw))


def _plant(data, r: _Reader) -> Plant | None:
    if "plant" not in data:
        return None
    raw = data["plant"]
    where = r.at(line_of(data, "plant"), "plant")

    def number(v):  # YAML reads 1.45e6 (no sign in the exponent) as text
        if isinstance(v, bool) or not isinstance(v, (int, float, str)) or not math.isfinite(float(v)):
            raise ValueError(v)
        return float(v)

    try:
        if (isinstance(raw, dict) and set(raw) == {"numerator", "denominator"}
                and all(isinstance(raw[k], list) and raw[k] for k in raw)):
            return Plant(tuple(map(number, raw["numerator"])), tuple(map(number, raw["denominator"])), where)
    except ValueError:
        pass
    r.problems.append(Problem(where, "a model of the loop's plant, from the current [A] to the measurement, "
                                     "SI: {numerator: [b0], denominator: [1, a2, a1]} (highest power first)"))
    return None


_MALFORMED = object()
"""The value of an override without ``=`` or without a value."""


def _parse_override(text) -> tuple[str, Value]:
    """``--set TARGET=VALUE`` as ``(target, Value)``; a malformed one's value is :data:`_MALFORMED`,
    reported where the parameters are changed (:func:`_change_parameter`)."""
    where = getattr(text, "where", None) or Location("--set", None, text)
    target, sep, value_text_ = text.partition("=")
    target = target.strip()
    if not sep or not value_text_.strip() and target not in SETTABLE_KEYS:
        return target, Value(_MALFORMED, where)
    return target, Value(_override_value(value_text_), where)


def _override_value(text: str):
    """The value of ``--set K=TEXT`` as YAML reads it (``5``, ``true``, ``'10 in'``): a plain
    number, boolean or text only (a YAML collection, tag or alias stays the text it is)."""
    text = text.strip()
    if len(text) > MAX_DESCRIPTION:
        return text
    try:
        value = yaml.safe_load(text)
    except (yaml.YAMLError, RecursionError):
        return text
    return value if isinstance(value, (str, int, float, bool)) else text
