"""The system graph: a scenario resolved against the component types.

:func:`resolve` turns a structurally valid :class:`~orchestrator.schema.Scenario` into a
:class:`System`: instances with every parameter in SI, connections expanded into plain
variable links (a TLM connection is four: ``p``, ``q`` from the Q-type to the C-type port,
``c``, ``Zc`` back; DESIGN section 2), the recorded variables, and the exchange stages the
master follows at each communication point. It reports every problem at once:

- unknown component types, instances, ports, variables and parameters (with the valid names);
- values that are not numbers or quantities of the right dimension (pint);
- connections between two C-type or two Q-type ports, between a port and a signal, between two
  outputs or two inputs, or of signals with different units; a port or input connected twice;
- a TLM port left unconnected; an algebraic loop; a start, stop or step time that makes no sense.

Exchange stages: an output that feeds through from an input (a one-section line's ``c``) can be
read only after that input is set. Stage 0 carries the links from outputs without such
dependencies (every Q-type output), stage 1 those that depend on stage-0 inputs, and so on; the
master runs the stages in order, then steps every FMU from the same values (Jacobi).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from .catalog import Catalog, ComponentType
from .errors import Location, Problem, ScenarioError
from .schema import DEFAULT_MAX_STEPS, Scenario, Value, choices_text, suggest
from .units import MAX_MAGNITUDE, Unit, UnitProblem, short_repr, templated, to_si

SECONDS = Unit("s", (("s", 1),))
WAVE_VARIABLES = ("c", "Zc")
FMI_INTEGER = (-2**31, 2**31 - 1)


def resolved_unit(t: ComponentType, variable: str, signal_unit: Unit | None) -> Unit | None:
    """A variable's unit: its declared one, or for a "1" with a unit template (``[A/M]``) the
    template with M the instance's signal unit, once that is known."""
    template = t.unit_template(variable)
    if template and signal_unit is not None:
        return templated(template, signal_unit)
    return t.variables[variable].unit


@dataclass(frozen=True)
class Instance:
    """One component instance with all its parameters resolved to SI."""

    name: str
    type: ComponentType
    parameters: dict[str, Any]
    given: dict[str, Location]
    where: Location
    signal_unit: Unit | None = None
    """For a unit-generic source: the unit of the inputs it drives."""

    def location_of(self, parameter: str) -> Location:
        return self.given.get(parameter, self.where)

    def unit(self, variable: str) -> Unit | None:
        """The unit of a variable, a templated one in the instance's signal unit."""
        return resolved_unit(self.type, variable, self.signal_unit)

    def unit_of(self, variable: str) -> str:
        """The unit name of a variable, the driven unit for a unit-generic output."""
        unit = self.unit(variable)
        return unit.name if unit is not None else ""


@dataclass(frozen=True)
class Link:
    """``dst`` input takes the value of ``src`` output at every communication point."""

    src: tuple[str, str]
    dst: tuple[str, str]
    where: Location


@dataclass(frozen=True)
class System:
    """A resolved scenario."""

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

    def recording(self, refs) -> "System":
        """The same system recording ``refs`` (``(instance, variable)`` pairs) too."""
        extra = tuple(r for r in map(tuple, refs) if r not in self.record)
        return dataclasses.replace(self, record=self.record + extra) if extra else self


def _split(ref: str) -> tuple[str, str]:
    instance, _, rest = ref.partition(".")
    return instance, rest


def resolve(scenario: Scenario, catalog: Catalog) -> System:
    """Resolve ``scenario`` against ``catalog``; raise :class:`ScenarioError` with every problem."""
    problems: list[Problem] = []
    types: dict[str, ComponentType] = {}
    for name, spec in scenario.components.items():
        if spec.type in catalog:
            types[name] = catalog[spec.type]
        elif spec.type:
            problems.append(Problem(spec.type_where, f"unknown component type {spec.type!r}"
                                                     f"{suggest(spec.type, list(catalog.types))}; "
                                                     f"types: {choices_text(sorted(catalog.types))}"))

    broken: set[str] = set()
    links, port_uses = _connections(scenario, types, problems, broken)
    for name, t in types.items():
        for port in t.ports:
            if (name, port) not in port_uses:
                problems.append(Problem(scenario.components[name].where,
                                        f"port {port} of {name} ({t.name}) is not connected; every hydraulic port "
                                        f"needs exactly one connection (ports of {t.name}: {choices_text(t.ports)})"))

    signal_units = _signal_units(scenario, types, links, problems)
    instances = {}
    for name, t in types.items():
        spec = scenario.components[name]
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
            converted = _convert(t, pname, value, signal_units.get(name), [] if name in broken else problems)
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
        instances[name] = Instance(name, t, params, given, spec.where, signal_units.get(name))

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
    max_steps = DEFAULT_MAX_STEPS
    if scenario.max_steps is not None:
        max_steps = _count(scenario.max_steps, problems)

    record = _record(scenario, types, problems)
    stages = _stages(links, types, problems) if not problems else ()
    if problems:
        raise ScenarioError(problems)
    return System(scenario, instances, tuple(links), stages, record, start, stop, step, output_interval, max_steps)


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


def _connections(scenario: Scenario, types: dict[str, ComponentType], problems: list[Problem], broken: set[str]):
    """The links of the connections. A connection with a problem is reported once: its instances
    go in ``broken`` (their values that depend on the connection are not reported again) and its
    ports count as connected (they are not reported as unconnected, but may be connected by
    another connection)."""
    links: list[Link] = []
    port_uses: dict[tuple[str, str], Location] = {}
    input_uses: dict[tuple[str, str], Location] = {}
    mentioned: dict[tuple[str, str], Location] = {}
    for conn in scenario.connections:
        if not _connect(conn, scenario, types, problems, links, port_uses, input_uses):
            for ref in conn.ends:
                instance, rest = _split(ref)
                broken.add(instance)
                if instance in types and rest in types[instance].ports:
                    mentioned.setdefault((instance, rest), conn.where)
    return links, {**mentioned, **port_uses}


def _connect(conn, scenario, types, problems, links, port_uses, input_uses) -> bool:
    """Check one connection and add its links; ``False`` if it has a problem (reported here, or for
    an end of an unknown type, already)."""
    ends = []
    for ref in conn.ends:
        instance, rest = _split(ref)
        if instance not in scenario.components:
            problems.append(Problem(conn.where, f"{ref!r}: no component {instance!r} in the scenario"
                                                f"{suggest(instance, scenario.components)}; components: "
                                                f"{choices_text(scenario.components)}"))
            ends.append(None)
            continue
        t = types.get(instance)
        if t is None:
            ends.append(None)  # its unknown type is reported already
            continue
        if rest in t.ports:
            ends.append(("port", instance, rest, t))
        elif rest in t.variables and t.variables[rest].causality in ("input", "output") \
                and t.port_of(rest) is None:
            ends.append(("signal", instance, rest, t))
        elif t.port_of(rest) is not None:
            problems.append(Problem(conn.where, f"{ref!r} is a variable of port {t.port_of(rest)}; connect the "
                                                f"port itself, e.g. [{instance}.{t.port_of(rest)}, ...]"))
            ends.append(None)
        else:
            names = list(t.ports) + t.signal_inputs + t.signal_outputs
            problems.append(Problem(conn.where, f"{ref!r} is not a port or signal of {instance} ({t.name})"
                                                f"{suggest(rest, names)}; ports: {choices_text(t.ports)}; "
                                                f"signals: {choices_text(t.signal_inputs + t.signal_outputs)}"))
            ends.append(None)
    if None in ends:
        return False
    (kind1, i1, n1, t1), (kind2, i2, n2, t2) = ends
    a, b = conn.ends
    if (i1, n1) == (i2, n2):
        problems.append(Problem(conn.where, f"{a!r} is connected to itself; a connection joins two different "
                                            f"{'ports' if kind1 == 'port' else 'signals'}"))
        return False
    if kind1 != kind2:
        port, signal = (a, b) if kind1 == "port" else (b, a)
        problems.append(Problem(conn.where, f"{port!r} is a hydraulic port and {signal!r} a signal; a "
                                            "connection joins two ports or an output and an input"))
        return False
    if kind1 == "port":
        k1, k2 = t1.ports[n1], t2.ports[n2]
        if k1 == k2:
            kind = "C-type (lines, volumes)" if k1 == "C" else "Q-type (valves, cylinders, sources)"
            other = "volume or a line" if k1 == "Q" else "valve, cylinder or source"
            problems.append(Problem(conn.where, f"{a!r} and {b!r} are both {kind} ports; a connection joins a "
                                                f"C-type and a Q-type port: put a {other} between them"))
            return False
        clash = False
        for inst, port, ref in ((i1, n1, a), (i2, n2, b)):
            if (inst, port) in port_uses:
                problems.append(Problem(conn.where, f"port {ref!r} is already connected at "
                                                    f"{port_uses[(inst, port)]}; a port takes one connection"))
                clash = True
        if clash:
            return False
        port_uses[(i1, n1)] = port_uses[(i2, n2)] = conn.where
        (qi, qn), (ci, cn) = ((i1, n1), (i2, n2)) if k1 == "Q" else ((i2, n2), (i1, n1))
        for v in ("p", "q"):
            links.append(Link((qi, f"{qn}.{v}"), (ci, f"{cn}.{v}"), conn.where))
        for v in WAVE_VARIABLES:
            links.append(Link((ci, f"{cn}.{v}"), (qi, f"{qn}.{v}"), conn.where))
    else:
        c1, c2 = t1.variables[n1].causality, t2.variables[n2].causality
        if c1 == c2:
            problems.append(Problem(conn.where, f"{a!r} and {b!r} are both {c1}s; a signal connection joins an "
                                                f"output to an input"))
            return False
        (si, sn), (di, dn) = ((i1, n1), (i2, n2)) if c1 == "output" else ((i2, n2), (i1, n1))
        if (di, dn) in input_uses:
            problems.append(Problem(conn.where, f"input '{di}.{dn}' is already connected at "
                                                f"{input_uses[(di, dn)]}; an input takes one connection"))
            return False
        su, du = types[si].variables[sn].unit, types[di].variables[dn].unit
        generic = (types[si].unit_generic and su is not None and su.name == "1") or types[di].unit_template(dn)
        if not generic and su is not None and du is not None and not su.same_dimension(du):
            problems.append(Problem(conn.where, f"'{si}.{sn}' is in {su.name} but '{di}.{dn}' in {du.name}; "
                                                f"a signal connection joins variables of the same unit"))
            return False
        input_uses[(di, dn)] = conn.where
        links.append(Link((si, sn), (di, dn), conn.where))
    return True


def _signal_units(scenario, types, links, problems) -> dict[str, Unit]:
    """For each generic instance, its signal unit M: for a source, the one unit of the inputs it
    drives; for a controller, the one unit of the outputs driving its templated inputs (its
    measurement). A source driving a controller's reference takes the controller's M."""
    found: dict[str, dict[str, Unit]] = {}
    sourced: list[tuple[str, str]] = []  # (source, generic instance it drives)
    for link in links:
        (si, sn), (di, dn) = link.src, link.dst
        if si not in types or di not in types:
            continue
        su, du = types[si].variables[sn].unit, types[di].variables[dn].unit
        if types[di].unit_template(dn):
            if types[si].unit_generic and su is not None and su.name == "1":
                sourced.append((si, di))
            elif su is not None:
                found.setdefault(di, {})[su.name] = su
        elif types[si].unit_generic and du is not None and du.name != "1":
            found.setdefault(si, {})[du.name] = du
    units = {}

    def settle(name, by_name):
        if len(by_name) > 1:
            problems.append(Problem(scenario.components[name].where,
                                    f"{name} connects to signals in different units ({choices_text(sorted(by_name))}); "
                                    f"its signals take one unit (use one source per unit, and feed a controller's "
                                    f"reference and measurement in one unit)"))
        else:
            units[name] = next(iter(by_name.values()))

    for name, by_name in found.items():
        if not types[name].unit_generic:
            settle(name, by_name)
    for src, ctl in sourced:
        if ctl in units:
            found.setdefault(src, {})[units[ctl].name] = units[ctl]
    for name, by_name in found.items():
        if types[name].unit_generic:
            settle(name, by_name)
    return units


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


def _record(scenario: Scenario, types: dict[str, ComponentType], problems: list[Problem]):
    if scenario.record is None:
        refs = []
        for name, t in types.items():
            refs += [(name, v) for v in t.outputs if v.rpartition(".")[2] not in WAVE_VARIABLES or t.port_of(v) is None]
        return tuple(refs)
    refs = []
    for value in scenario.record:
        instance, variable = _split(value.raw)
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


def _stages(links: list[Link], types: dict[str, ComponentType], problems: list[Problem]):
    """Group the links into exchange stages (see the module docstring).

    An output's earliest stage is 0 without feed-through, else one after the latest link that
    feeds an input it depends on. Each output is then moved to the latest stage that still
    precedes every output depending on it, so that every instance is read and written as few
    times per step as possible (a line's ``Zc`` travels with its ``c``).
    """
    feeding = {link.dst: link for link in links}
    earliest: dict[tuple[str, str], int] = {}

    def depends_on(ref):
        instance, variable = ref
        return [(instance, d) for d in types[instance].feedthrough.get(variable, ()) if (instance, d) in feeding]

    def level(ref, trail):
        if ref in earliest:
            return earliest[ref]
        if ref in trail:
            loop = " -> ".join(f"{i}.{v}" for i, v in trail[trail.index(ref):] + [ref])
            raise _Loop(loop)
        earliest[ref] = max((1 + level(feeding[dep].src, trail + [ref]) for dep in depends_on(ref)), default=0)
        return earliest[ref]

    try:
        sources = list(dict.fromkeys(link.src for link in links))
        for ref in sources:
            level(ref, [])
    except _Loop as loop:
        problems.append(Problem(links[0].where, f"algebraic loop through direct feed-through: {loop}; put a "
                                                f"component with a delay (a line) in the loop"))
        return ()
    last = max(earliest.values(), default=-1)
    dependents: dict[tuple[str, str], list[tuple[str, str]]] = {}
    for ref in sources:
        for dep in depends_on(ref):
            dependents.setdefault(feeding[dep].src, []).append(ref)
    stage: dict[tuple[str, str], int] = {}
    for ref in sorted(sources, key=lambda r: -earliest[r]):
        stage[ref] = min([last] + [stage[d] - 1 for d in dependents.get(ref, ())])
    return tuple(tuple(link for link in links if stage[link.src] == k) for k in range(last + 1))


class _Loop(Exception):
    pass
