"""The master's exchange plan: which values move where at each communication point.

The system's links are grouped in stages (:attr:`orchestrator.core.system.System.stages`); a stage's
reads all happen before its writes, so a stage is a Jacobi exchange and the stages run in an
order that lets feed-through values settle. The plan is made once before the run; the master's
per-step loop only follows it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from .backend import ComponentInstance
from .system import System


# The exchange plan: named tuples (the per-step loop unpacks them as plain tuples, no attribute
# lookups in the hot path).
class Read(NamedTuple):
    """Read the variables of ``handles`` from ``instance`` (one read per instance and stage).

    Attributes
    ----------
    instance : ComponentInstance
    handles : Any
        From ``instance.handles(names)``.
    """

    instance: ComponentInstance
    handles: Any


class Write(NamedTuple):
    """Set the variables of ``handles`` of ``instance`` to the stage's read values ``picks``.

    Attributes
    ----------
    instance : ComponentInstance
    handles : Any
        From ``instance.handles(names)``.
    picks : list of tuple of (int, int)
        One per variable, in the order of ``handles``: ``(a, b)`` is value ``b`` of the stage's read ``a``.
    """

    instance: ComponentInstance
    handles: Any
    picks: list[tuple[int, int]]


class Stage(NamedTuple):
    """One stage of the exchange: its reads, then its writes.

    Attributes
    ----------
    reads : list of Read
    writes : list of Write
    recorded : list of tuple of (int, int, int)
        ``(column, a, b)``: record column ``column`` from value ``b`` of read ``a``.
    """

    reads: list[Read]
    writes: list[Write]
    recorded: list[tuple[int, int, int]]


class FinalRead(NamedTuple):
    """A read for recorded values no stage read.

    Attributes
    ----------
    instance : ComponentInstance
    handles : Any
    recorded : list of tuple of (int, int)
        ``(column, b)``: record column ``column`` from value ``b`` of this read.
    """

    instance: ComponentInstance
    handles: Any
    recorded: list[tuple[int, int]]


class ExchangePlan(NamedTuple):
    """The whole exchange of a communication point, and the record's columns and units.

    Attributes
    ----------
    stages : list of Stage
        In the order the master carries them out.
    final_reads : list of FinalRead
        After the stages, on the points that are recorded.
    columns : list of str
        ``time``, then ``<instance>.<variable>`` for each recorded variable.
    units : list of str
        The unit of each column (``s`` for ``time``), SI.
    """

    stages: list[Stage]
    final_reads: list[FinalRead]
    columns: list[str]
    units: list[str]


def exchange_plan(system: System, inst: dict[str, ComponentInstance]) -> ExchangePlan:
    """The exchange plan of ``system`` with the instances ``inst``, made once before the run.

    Per stage: the reads (one per instance), the writes (one per instance) and which read
    values are recorded; then the reads for recorded values no stage read. A recorded output
    without feed-through is taken from any read of its instance; a recorded input is read after
    the stage that writes it.

    Parameters
    ----------
    system : System
        Its :attr:`~orchestrator.core.system.System.stages` and recorded variables.
    inst : dict[str, ComponentInstance]
        The instances by name; the plan holds their handles.

    Returns
    -------
    ExchangePlan
    """
    record_at = {ref: 1 + k for k, ref in enumerate(system.record)}
    written_in = {link.dst: k for k, links in enumerate(system.stages) for link in links}
    pending = dict(record_at)
    plan = []
    for k, links in enumerate(system.stages):
        names: dict[str, list[str]] = {}
        for link in links:
            names.setdefault(link.src[0], [])
            if link.src[1] not in names[link.src[0]]:
                names[link.src[0]].append(link.src[1])
        for ref in list(pending):
            instance, variable = ref
            if instance not in names:
                continue
            t = system.instances[instance].type
            deps = [ref] if variable in t.inputs else [(instance, d) for d in t.feedthrough.get(variable, ())]
            if all(written_in.get(dep, -1) < k for dep in deps) and variable not in names[instance]:
                names[instance].append(variable)
        order = list(names)
        reads = [Read(inst[i], inst[i].handles(names[i])) for i in order]
        targets: dict[str, list] = {}
        for link in links:
            targets.setdefault(link.dst[0], []).append(
                (link.dst[1], order.index(link.src[0]), names[link.src[0]].index(link.src[1])))
        writes = [Write(inst[d], inst[d].handles([v for v, _, _ in picks]), [(a, b) for _, a, b in picks])
                  for d, picks in targets.items()]
        recorded = []
        for ref in list(pending):
            instance, variable = ref
            if instance in names and variable in names[instance]:
                recorded.append((pending.pop(ref), order.index(instance), names[instance].index(variable)))
        plan.append(Stage(reads, writes, recorded))
    final: dict[str, list[tuple[int, str]]] = {}
    for (instance, variable), column in pending.items():
        final.setdefault(instance, []).append((column, variable))
    final_reads = [FinalRead(inst[i], inst[i].handles([v for _, v in cols]), [(c, b) for b, (c, _) in enumerate(cols)])
                   for i, cols in final.items()]
    columns = ["time"] + [f"{i}.{v}" for i, v in system.record]
    units = ["s"] + [system.instances[i].unit_of(v) for i, v in system.record]
    return ExchangePlan(plan, final_reads, columns, units)


__all__ = ["ExchangePlan", "FinalRead", "Read", "Stage", "Write", "exchange_plan"]
