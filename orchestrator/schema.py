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

Reading is bounded in time and memory whatever the file holds: a scenario is UTF-8 text of at
most :data:`MAX_FILE_BYTES`; its nesting is at most :data:`MAX_DEPTH` deep and, with its YAML
aliases expanded, at most :data:`MAX_NODES` values (an "alias bomb" is refused before it is
built); a description is at most :data:`MAX_DESCRIPTION` characters.
This module checks structure and types; :mod:`orchestrator.system` checks the contents against
the component types (names, ports, units, connectivity). Both report through
:class:`~orchestrator.errors.ScenarioError`, all problems at once.
"""

from __future__ import annotations

import math
import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import Location, Problem, ScenarioError

TOP_LEVEL_KEYS = ("description", "start_time", "stop_time", "step", "output_interval", "max_steps", "components",
                  "connections", "record", "plant")
SETTABLE_KEYS = ("start_time", "stop_time", "step", "output_interval", "max_steps")
"""Top-level keys ``--set KEY=VALUE`` may change."""
COMPONENT_KEYS = ("type", "parameters", "description")
DEFAULT_MAX_STEPS = 5_000_000
"""The longest run (in communication steps) a scenario takes unless it says ``max_steps``:
about ten minutes of the servo system through the FMUs."""
MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 64
MAX_NODES = 100_000
MAX_DESCRIPTION = 2000


class Override(str):
    """An ``INSTANCE.PARAM=VALUE`` (or ``KEY=VALUE``) change as text, with where it was given
    (``--set``, a ``--grid`` axis, a sweep or comparison file's line)."""

    where: Location

    def __new__(cls, text: str, where: Location | None = None) -> "Override":
        obj = super().__new__(cls, text)
        obj.where = where if where is not None else Location("--set", None, str(text))
        return obj

    def __reduce__(self):
        return (Override, (str(self), self.where))


class _Mapping(dict):
    """A dict that remembers the line of each key."""

    lines: dict


class _Sequence(list):
    """A list that remembers the line of each item."""

    lines: list


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader, keeping line numbers and noting duplicate keys with their path."""

    duplicates: list
    path: list


def _mapping(loader: _Loader, node: yaml.MappingNode) -> _Mapping:
    loader.flatten_mapping(node)
    result = _Mapping()
    result.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if isinstance(key, (dict, list)):
            raise yaml.constructor.ConstructorError(None, None, "a mapping key must be a plain value",
                                                    key_node.start_mark)
        if key in result:
            loader.duplicates.append((".".join(loader.path + [str(key)]), key, key_node.start_mark.line + 1))
        loader.path.append(str(key))
        result[key] = loader.construct_object(value_node, deep=True)
        loader.path.pop()
        result.lines[key] = key_node.start_mark.line + 1
    return result


def _sequence(loader: _Loader, node: yaml.SequenceNode) -> _Sequence:
    result = _Sequence()
    for i, item in enumerate(node.value):
        loader.path.append(f"[{i}]")
        result.append(loader.construct_object(item, deep=True))
        loader.path.pop()
    result.lines = [item.start_mark.line + 1 for item in node.value]
    return result


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


@dataclass(frozen=True)
class Value:
    """A value as written (a number, or a string such as ``"10 in"``), with where it was."""

    raw: Any
    where: Location


@dataclass(frozen=True)
class ComponentSpec:
    name: str
    type: str
    parameters: dict[str, Value]
    where: Location
    type_where: Location


@dataclass(frozen=True)
class ConnectionSpec:
    ends: tuple[str, str]
    where: Location


@dataclass(frozen=True)
class Scenario:
    """A scenario as written, checked for structure (not yet against the components)."""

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
    plant: "Plant | None" = None
    """An optional model of a control loop's plant (``orchestrate vss-check`` uses it)."""
    output_interval: Value | None = None
    max_steps: Value | None = None


@dataclass(frozen=True)
class Plant:
    """A transfer function from the valve current [A] to the measured variable, SI."""

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    where: Location


def suggest(word: str, choices: list[str] | tuple[str, ...]) -> str:
    """``" (did you mean 'x'?)"`` for a close match among ``choices``, else ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def choices_text(choices) -> str:
    return ", ".join(str(c) for c in choices) if choices else "none"


def read_text(path: Path, what: str) -> str:
    """The text of ``path``: UTF-8 (a byte-order mark allowed), at most :data:`MAX_FILE_BYTES`;
    raise :class:`ScenarioError` saying what is wrong, and where, otherwise."""
    source = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ScenarioError([Problem(Location(source, None, ""), f"cannot read the {what}: {e.strerror or e}")]) \
            from None
    if len(data) > MAX_FILE_BYTES:
        size = Path(path).stat().st_size if Path(path).is_file() else len(data)
        raise ScenarioError([Problem(Location(source, None, ""),
                                     f"the {what} is {size / 2**20:.1f} MiB; a {what} is at most "
                                     f"{MAX_FILE_BYTES // 1024} kiB of text")])
    for bom, name in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"), (b"\xff\xfe", "UTF-16"),
                      (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom):
            raise ScenarioError([Problem(Location(source, 1, ""), f"the {what} is {name} text; save it as UTF-8")])
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise ScenarioError([Problem(Location(source, line, ""),
                                     f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); save the "
                                     f"{what} as UTF-8")]) from None


def _check_size(text: str, source: str) -> None:
    """Refuse, before anything is built, YAML nested deeper than :data:`MAX_DEPTH` or that
    expands through aliases to more than :data:`MAX_NODES` values (one pass over the events)."""
    depth, anchors = 0, {}
    counts = [0]  # values in each open collection, expanded
    opened: list[str | None] = []
    try:
        for event in yaml.parse(text, Loader=_Loader):
            if isinstance(event, yaml.AliasEvent):
                counts[-1] += anchors.get(event.anchor, 1)
            elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise ScenarioError([Problem(Location(source, event.start_mark.line + 1, ""),
                                                 f"nested more than {MAX_DEPTH} levels deep")])
                counts.append(1)
                opened.append(event.anchor)
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
                size = counts.pop()
                anchor = opened.pop()
                if anchor is not None:
                    anchors[anchor] = size
                counts[-1] += size
            elif isinstance(event, yaml.ScalarEvent):
                counts[-1] += 1
                if event.anchor is not None:
                    anchors[event.anchor] = 1
            if counts[-1] > MAX_NODES or sum(counts) > MAX_NODES:
                line = event.start_mark.line + 1 if event.start_mark is not None else None
                raise ScenarioError([Problem(Location(source, line, ""),
                                             f"more than {MAX_NODES} values with its YAML aliases expanded; a "
                                             f"scenario is a few hundred")])
    except yaml.YAMLError:
        return  # the loader says what is wrong, with its line


def _yaml_problem(e: yaml.YAMLError, text: str, source: str) -> tuple[Location, str]:
    """Where in ``text`` PyYAML's error is, and what it says, on one line."""
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    if mark is not None:
        line = mark.line + 1
    elif isinstance(getattr(e, "position", None), int):  # a character YAML does not accept
        line = text[:e.position].count("\n") + 1
    else:
        line = None
    if isinstance(e, yaml.reader.ReaderError):
        character = chr(e.character) if isinstance(e.character, int) else e.character
        what_wrong = f"the character {character!r} is not allowed in YAML ({e.reason})"
    else:
        what_wrong = getattr(e, "problem", None) or str(e)
    return Location(source, line, ""), "not valid YAML: " + " ".join(str(what_wrong).split())


def read_yaml(path: Path, what: str) -> tuple[object, list[Problem], str]:
    """Parse ``path`` safely, keeping line numbers: ``(data, problems, text)``, the problems
    being duplicate keys; raise :class:`ScenarioError` if the file cannot be read or parsed."""
    source = str(path)
    text = read_text(path, what)
    _check_size(text, source)
    loader = _Loader(text)
    loader.duplicates = []
    loader.path = []
    try:
        data = loader.get_single_data()
    except yaml.YAMLError as e:
        raise ScenarioError([Problem(*_yaml_problem(e, text, source))]) from None
    finally:
        loader.dispose()
    problems = [Problem(Location(source, line, key_path.replace(".[", "[")), f"the key {key!r} appears more than once")
                for key_path, key, line in loader.duplicates]
    return data, problems, text


def load_scenario(path: str | Path, overrides: list[str] = ()) -> Scenario:
    """Read and structurally check the scenario at ``path``, with ``--set`` ``overrides``
    (``"INSTANCE.PARAM=VALUE"``); raise :class:`ScenarioError` listing every problem."""
    path = Path(path)
    source = str(path)

    def at(line, key_path):
        return Location(source, line, key_path)

    data, problems, text = read_yaml(path, "scenario")
    if not isinstance(data, _Mapping):
        raise ScenarioError(problems + [Problem(at(1, ""), "a scenario is a mapping with the keys "
                                                          + choices_text(TOP_LEVEL_KEYS))])

    def line_of(mapping, key):
        return mapping.lines.get(key) if isinstance(mapping, _Mapping) else None

    for key in data:
        if key not in TOP_LEVEL_KEYS:
            problems.append(Problem(at(line_of(data, key), str(key)),
                                    f"unknown key{suggest(key, TOP_LEVEL_KEYS)}; valid keys: "
                                    + choices_text(TOP_LEVEL_KEYS)))

    def required(key):
        if key not in data or data[key] is None:
            problems.append(Problem(at(line_of(data, key) or 1, key), "missing: the scenario must give " + key))
            return None
        return data[key]

    description = data.get("description") or ""
    if not isinstance(description, str):
        problems.append(Problem(at(line_of(data, "description"), "description"), "must be text"))
        description = ""
    elif len(description) > MAX_DESCRIPTION:
        problems.append(Problem(at(line_of(data, "description"), "description"),
                                f"is {len(description)} characters long; a description is at most {MAX_DESCRIPTION} "
                                f"(put longer notes in YAML comments)"))
        description = description[:MAX_DESCRIPTION]

    settings = {}  # top-level values --set changes: key -> Value
    for text_override in overrides:
        target, sep, value_text = text_override.partition("=")
        if sep and target.strip() in SETTABLE_KEYS:
            where = getattr(text_override, "where", None) or Location("--set", None, text_override)
            settings[target.strip()] = Value(_override_value(value_text), where)

    stop = settings.get("stop_time") or Value(required("stop_time"), at(line_of(data, "stop_time"), "stop_time"))
    start = settings.get("start_time") or Value(data.get("start_time", 0.0), at(line_of(data, "start_time"),
                                                                                 "start_time"))
    step = settings.get("step") or Value(data.get("step", "auto"), at(line_of(data, "step"), "step"))
    output_interval = settings.get("output_interval") or (
        Value(data["output_interval"], at(line_of(data, "output_interval"), "output_interval"))
        if data.get("output_interval") is not None else None)
    max_steps = settings.get("max_steps") or (
        Value(data["max_steps"], at(line_of(data, "max_steps"), "max_steps"))
        if data.get("max_steps") is not None else None)

    components: dict[str, ComponentSpec] = {}
    raw_components = required("components")
    if raw_components is not None and not isinstance(raw_components, _Mapping):
        problems.append(Problem(at(line_of(data, "components"), "components"),
                                "must map instance names to components, e.g. 'valve: {type: Servovalve}'"))
    elif raw_components is not None:
        for name, spec in raw_components.items():
            key_path = f"components.{name}"
            line = line_of(raw_components, name)
            if not isinstance(name, str) or not name.isidentifier():
                problems.append(Problem(at(line, key_path), "an instance name must be an identifier "
                                                            "(letters, digits, underscores)"))
                continue
            if not isinstance(spec, _Mapping):
                problems.append(Problem(at(line, key_path), "must be a mapping with 'type' and optional 'parameters'"))
                continue
            for key in spec:
                if key not in COMPONENT_KEYS:
                    problems.append(Problem(at(line_of(spec, key), f"{key_path}.{key}"),
                                            f"unknown key{suggest(key, COMPONENT_KEYS)}; valid keys: "
                                            + choices_text(COMPONENT_KEYS)))
            type_name = spec.get("type")
            if not isinstance(type_name, str) or not type_name:
                problems.append(Problem(at(line_of(spec, "type") or line, f"{key_path}.type"),
                                        "missing: every component needs a 'type' (an FMU model name)"))
                type_name = ""
            params: dict[str, Value] = {}
            raw_params = spec.get("parameters") or {}
            if not isinstance(raw_params, _Mapping) and raw_params != {}:
                problems.append(Problem(at(line_of(spec, "parameters"), f"{key_path}.parameters"),
                                        "must map parameter names to values"))
            else:
                for pname, value in raw_params.items():
                    where = at(line_of(raw_params, pname), f"{key_path}.parameters.{pname}")
                    if value is None:
                        problems.append(Problem(where, "missing value: give the parameter a value or remove it"))
                        continue
                    params[str(pname)] = Value(value, where)
            components[name] = ComponentSpec(name, type_name, params, at(line, key_path),
                                             at(line_of(spec, "type") or line, f"{key_path}.type"))

    connections: list[ConnectionSpec] = []
    raw_connections = required("connections")
    if raw_connections is not None and not isinstance(raw_connections, _Sequence):
        problems.append(Problem(at(line_of(data, "connections"), "connections"),
                                "must be a list of pairs, e.g. '- [valve.A, line_a.a]'"))
    elif raw_connections is not None:
        for i, item in enumerate(raw_connections):
            where = at(raw_connections.lines[i], f"connections[{i}]")
            if (not isinstance(item, list) or len(item) != 2
                    or not all(isinstance(e, str) and e.count(".") >= 1 for e in item)):
                problems.append(Problem(where, f"{item!r} is not a pair of 'instance.port' or 'instance.variable' "
                                               "names, e.g. [valve.A, line_a.a]"))
                continue
            connections.append(ConnectionSpec((item[0].strip(), item[1].strip()), where))

    record = None
    if "record" in data:
        raw_record = data["record"]
        if not isinstance(raw_record, _Sequence) or not all(isinstance(r, str) for r in raw_record):
            problems.append(Problem(at(line_of(data, "record"), "record"),
                                    "must be a list of 'instance.variable' names"))
        else:
            record = tuple(Value(r.strip(), at(raw_record.lines[i], f"record[{i}]")) for i, r in enumerate(raw_record))

    plant = None
    if "plant" in data:
        raw = data["plant"]
        where = at(line_of(data, "plant"), "plant")

        def number(v):  # YAML reads 1.45e6 (no sign in the exponent) as text
            if isinstance(v, bool) or not isinstance(v, (int, float, str)) or not math.isfinite(float(v)):
                raise ValueError(v)
            return float(v)

        try:
            if not (isinstance(raw, dict) and set(raw) == {"numerator", "denominator"}
                    and all(isinstance(raw[k], list) and raw[k] for k in raw)):
                raise ValueError(raw)
            plant = Plant(tuple(map(number, raw["numerator"])), tuple(map(number, raw["denominator"])), where)
        except ValueError:
            plant = None
        if plant is None:
            problems.append(Problem(where, "a model of the loop's plant, from the current [A] to the measurement, "
                                           "SI: {numerator: [b0], denominator: [1, a2, a1]} (highest power first)"))

    for text_override in overrides:
        where = getattr(text_override, "where", None) or Location("--set", None, text_override)
        target, sep, value_text = text_override.partition("=")
        if sep and target.strip() in SETTABLE_KEYS:
            continue  # taken above
        instance, dot, pname = target.strip().partition(".")
        if not sep or not dot or not instance or not pname or not value_text.strip():
            problems.append(Problem(where, f"expected INSTANCE.PARAMETER=VALUE, e.g. line_a.length='100 in', or "
                                           f"KEY=VALUE for one of {choices_text(SETTABLE_KEYS)}"
                                           f"{suggest(target.strip(), SETTABLE_KEYS) if not dot else ''}"))
            continue
        if instance not in components:
            problems.append(Problem(where, f"no component {instance!r} in the scenario{suggest(instance, components)}; "
                                           f"components: {choices_text(components)}"))
            continue
        spec = components[instance]
        spec.parameters[pname] = Value(_override_value(value_text), where)

    if problems:
        raise ScenarioError(problems)
    return Scenario(path, description, start, stop, step, components, tuple(connections), record, text,
                    tuple(overrides), plant, output_interval, max_steps)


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
