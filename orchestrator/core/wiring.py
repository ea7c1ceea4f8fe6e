"""The wiring of a system: connections checked and expanded into variable links, the signal
units of unit-generic instances, and the exchange stages (see :mod:`orchestrator.core.system`).

A TLM connection is four links (``p``, ``q`` from the Q-type to the C-type port, ``c``, ``Zc``
back; DESIGN section 2); a signal connection is one. Every problem is noted with the
connection's place, all at once.
"""

from __future__ import annotations

from dataclasses import dataclass

from .catalog import ComponentType
from .errors import Location, Problem
from .reading import choices_text, suggest
from .scenario import Scenario
from .units import Unit

WAVE_VARIABLES = ("c", "Zc")


@dataclass(frozen=True)
class Link:
    """``dst`` input takes the value of ``src`` output at every communication point.

    Attributes
    ----------
    src, dst : tuple of (str, str)
        ``(instance, variable)``: ``("valve", "A.p")``, ``("line_a", "a.p")``.
    where : Location
        Of the connection it comes from.
    """

    src: tuple[str, str]
    dst: tuple[str, str]
    where: Location


def split_ref(ref: str) -> tuple[str, str]:
    """Split a reference into its instance and the rest.

    Parameters
    ----------
    ref : str
        ``"instance.port"`` or ``"instance.variable"`` as a scenario writes it.

    Returns
    -------
    tuple of (str, str)
        The part before the first dot and the rest: ``"line_a.a.p"`` -> ``("line_a", "a.p")``.
    """
    instance, _, rest = ref.partition(".")
    return instance, rest


def connections(scenario: Scenario, types: dict[str, ComponentType], problems: list[Problem], broken: set[str]):
    """The links of the connections. A connection with a problem is reported once: its instances
    go in ``broken`` (their values that depend on the connection are not reported again) and its
    ports count as connected (they are not reported as unconnected, but may be connected by
    another connection).

    Parameters
    ----------
    scenario : Scenario
    types : dict[str, ComponentType]
        Each instance's type, for the instances of a known type.
    problems : list of Problem
        Gets each connection's problem.
    broken : set of str
        Gets the instances of each connection with a problem.

    Returns
    -------
    links : list of Link
        Four per TLM connection, one per signal connection.
    port_uses : dict[tuple[str, str], Location]
        ``(instance, port)`` -> the connection that connects it.
    """
    links: list[Link] = []
    port_uses: dict[tuple[str, str], Location] = {}
    input_uses: dict[tuple[str, str], Location] = {}
    mentioned: dict[tuple[str, str], Location] = {}
    for conn in scenario.connections:
        if not _connect(conn, scenario, types, problems, links, port_uses, input_uses):
            for ref in conn.ends:
                instance, rest = split_ref(ref)
                broken.add(instance)
                if instance in types and rest in types[instance].ports:
                    mentioned.setdefault((instance, rest), conn.where)
    return links, {**mentioned, **port_uses}


def _connect(conn, scenario, types, problems, links, port_uses, input_uses) -> bool:
    """Check one connection and add its links; ``False`` if it has a problem (reported here, or for
    an end of an unknown type, already)."""
    ends = [_end(ref, conn, scenario, types, problems) for ref in conn.ends]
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
        return _connect_ports(conn, ends, problems, links, port_uses)
    return _connect_signals(conn, ends, types, problems, links, input_uses)


def _end(ref: str, conn, scenario, types, problems):
    """``(kind, instance, name, type)`` of one end of a connection, or None (its problem noted)."""
    instance, rest = split_ref(ref)
    if instance not in scenario.components:
        problems.append(Problem(conn.where, f"{ref!r}: no component {instance!r} in the scenario"
                                            f"{suggest(instance, scenario.components)}; components: "
                                            f"{choices_text(scenario.components)}"))
        return None
    t = types.get(instance)
    if t is None:
        return None  # its unknown type is reported already
    if rest in t.ports:
        return ("port", instance, rest, t)
    if rest in t.variables and t.variables[rest].causality in ("input", "output") and t.port_of(rest) is None:
        return ("signal", instance, rest, t)
    if t.port_of(rest) is not None:
        problems.append(Problem(conn.where, f"{ref!r} is a variable of port {t.port_of(rest)}; connect the "
                                            f"port itself, e.g. [{instance}.{t.port_of(rest)}, ...]"))
        return None
    names = list(t.ports) + t.signal_inputs + t.signal_outputs
    problems.append(Problem(conn.where, f"{ref!r} is not a port or signal of {instance} ({t.name})"
                                        f"{suggest(rest, names)}; ports: {choices_text(t.ports)}; "
                                        f"signals: {choices_text(t.signal_inputs + t.signal_outputs)}"))
    return None


def _connect_ports(conn, ends, problems, links, port_uses) -> bool:
    """A TLM connection: a C-type and a Q-type port, each connected once; four links."""
    (_, i1, n1, t1), (_, i2, n2, t2) = ends
    a, b = conn.ends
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
    return True


def _connect_signals(conn, ends, types, problems, links, input_uses) -> bool:
    """A signal connection: an output to an input connected once, in the same unit; one link."""
    (_, i1, n1, t1), (_, i2, n2, t2) = ends
    a, b = conn.ends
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


def signal_units(scenario, types, links, problems) -> dict[str, Unit]:
    """For each generic instance, its signal unit M: for a source, the one unit of the inputs it
    drives; for a controller, the one unit of the outputs driving its templated inputs (its
    measurement). A source driving a controller's reference takes the controller's M.

    Parameters
    ----------
    scenario : Scenario
        For the instances' places in the messages.
    types : dict[str, ComponentType]
    links : list of Link
    problems : list of Problem
        Gets a problem for an instance connected to signals in more than one unit.

    Returns
    -------
    dict[str, Unit]
        Instance name -> M, for the generic instances whose M is known.
    """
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


def stages(links: list[Link], types: dict[str, ComponentType], problems: list[Problem]):
    """Group the links into exchange stages (see the module docstring).

    An output's earliest stage is 0 without feed-through, else one after the latest link that
    feeds an input it depends on. Each output is then moved to the latest stage that still
    precedes every output depending on it, so that every instance is read and written as few
    times per step as possible (a line's ``Zc`` travels with its ``c``).

    Parameters
    ----------
    links : list of Link
    types : dict[str, ComponentType]
        For each output's feed-through.
    problems : list of Problem
        Gets a problem for an algebraic loop (a cycle of direct feed-through).

    Returns
    -------
    tuple of tuple of Link
        The stages in order; empty if there is a loop.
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
