"""The co-simulation master: set-up at the Courant step, then a Jacobi loop (DESIGN sections 2, 3).

Set-up (:func:`prepare`): instantiate every component, set its parameters, and choose the step.

- ``step: auto``: ``h`` is the smallest natural step of the lines, ``wave_travel_time /
  sections`` (sections 4 where the scenario leaves them at 0). Every line whose sections are 0
  then gets ``N = max(1, round(wave_travel_time / h))``; the line keeps its capacitance exact
  and reports the wave-speed deviation ``wave_travel_time/(N h) - 1``.
- an explicit step: every line with sections 0 gets ``N = round(wave_travel_time / h)``,
  which must be at least 1.
- every component with a ``time_step`` parameter is set to ``h``.

Each FMU checks its parameters when initialisation ends; what it rejects becomes a scenario
error at the parameter's line in the scenario file.

Run (:func:`run`): at each communication point ``t_n = t0 + n h`` the exchange stages of the
system are carried out in order (outputs read, inputs set, FMU by FMU in one call each), the
recorded variables are read, and every FMU steps from ``t_n`` to ``t_n + h`` from the same
values. With TLM coupling this is exact, not an approximation.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .errors import InitializationFailed, Location, Problem, ScenarioError, SimulationError
from .system import System

DEFAULT_SECTIONS = 4
STEP_CHECK_TOLERANCE = 1e-9
"""Relative tolerance of the check that every fixed-step component runs at the master's step."""


@dataclass
class LineSetup:
    """How a line was set up: what the run metadata reports."""

    sections: int
    wave_travel_time: float
    communication_step: float
    wave_speed_deviation: float
    sections_chosen: bool


@dataclass
class Prepared:
    """A system with its instances initialised and the step chosen."""

    system: System
    backend: object
    instances: dict
    step: float
    n_steps: int
    lines: dict[str, LineSetup]
    parameters: dict[str, dict]
    """Every parameter of every instance as set, SI."""

    def close(self) -> None:
        for inst in self.instances.values():
            inst.close()
        self.backend.close()


@dataclass
class Result:
    """Recorded values: ``data[:, 0]`` is time [s], column ``j`` is ``columns[j]`` [SI]."""

    columns: list[str]
    units: list[str]
    data: np.ndarray
    wall_time: float
    n_steps: int
    extra: dict = field(default_factory=dict)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, self.columns.index(column)]

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]


def prepare(system: System, backend) -> Prepared:
    """Instantiate and initialise every component of ``system`` with ``backend``."""
    instances = {}
    try:
        for name, inst in system.instances.items():
            instances[name] = backend.instantiate(inst)
        return _initialise(system, backend, instances)
    except BaseException:
        for inst in instances.values():
            inst.close()
        backend.close()
        raise


def _initialise(system: System, backend, instances: dict) -> Prepared:
    problems: list[Problem] = []
    set_later = {"sections", "time_step"}
    parameters = {}
    for name, inst in system.instances.items():
        values = dict(inst.parameters)
        if inst.type.fixed_step:
            values = {k: v for k, v in values.items() if k not in set_later}
        instances[name].set_parameters(values)
        instances[name].enter_initialization(system.start_time, system.stop_time)
        parameters[name] = dict(inst.parameters)

    lines = {name: inst for name, inst in system.instances.items() if inst.type.is_line}
    fixed = {name: inst for name, inst in system.instances.items() if inst.type.fixed_step}
    travel = {name: instances[name].calculated("wave_travel_time") for name in lines}
    for name, value in travel.items():
        if not (math.isfinite(value) and value > 0):
            problems.append(Problem(lines[name].where, f"the line's wave travel time is {value!r} s: its length, "
                                                       "bulk_modulus and density must be positive"))
    if problems:
        raise ScenarioError(problems)

    step = system.step
    if step is None:
        if not lines:
            where = system.scenario.step.where
            raise ScenarioError([Problem(where, "step: auto takes the step from the lines, and this scenario has "
                                                "none; give the step, e.g. 'step: 57 us'")])
        step = min(travel[n] / (system.instances[n].parameters["sections"] or DEFAULT_SECTIONS) for n in lines)

    setups = {}
    for name, inst in lines.items():
        given = inst.parameters["sections"]
        n = given or max(0 if system.step is not None else 1, round(travel[name] / step))
        if n == 0:
            problems.append(Problem(system.scenario.step.where,
                                    f"step = {step:.6g} s is longer than twice the wave travel time of {name} "
                                    f"({travel[name]:.6g} s), which would leave it no section; use a step of at most "
                                    f"{travel[name]:.6g} s or 'step: auto'"))
            continue
        setups[name] = LineSetup(n, travel[name], step, travel[name] / (n * step) - 1.0, not given)
        instances[name].set_parameters({"sections": n, "time_step": step})
        parameters[name].update(sections=n, time_step=step)
    for name in fixed:
        if name not in lines:
            instances[name].set_parameters({"time_step": step})
            parameters[name]["time_step"] = step
    if problems:
        raise ScenarioError(problems)

    for name, inst in system.instances.items():
        try:
            instances[name].initialize()
        except InitializationFailed as e:
            for pname, message in e.problems:
                where = inst.location_of(pname) if pname else inst.where
                if pname in ("sections", "time_step") and pname not in inst.given:
                    where = system.scenario.step.where
                problems.append(Problem(where, f"{name} ({inst.type.name}) rejects {message}"))
    if problems:
        raise ScenarioError(problems)

    for name in fixed:
        needed = instances[name].calculated("communication_step")
        if not abs(needed - step) <= STEP_CHECK_TOLERANCE * step:
            raise ScenarioError([Problem(system.instances[name].where,
                                         f"{name} needs a step of {needed:.9g} s, the master uses {step:.9g} s")])

    span = system.stop_time - system.start_time
    n_steps = max(1, math.ceil(span / step - 1e-9))
    return Prepared(system, backend, instances, step, n_steps, setups, parameters)


def run(prepared: Prepared, progress: Callable[[float], None] | None = None) -> Result:
    """Co-simulate ``prepared`` from its start to its stop time; raise :class:`SimulationError`."""
    system = prepared.system
    inst = prepared.instances
    h, n_steps, t0 = prepared.step, prepared.n_steps, system.start_time

    # Each stage: one read per source instance, one write per destination instance.
    stages = []
    for links in system.stages:
        sources: dict[str, list[str]] = {}
        for link in links:
            sources.setdefault(link.src[0], [])
            if link.src[1] not in sources[link.src[0]]:
                sources[link.src[0]].append(link.src[1])
        order = list(sources)
        reads = [(inst[s], inst[s].handles(sources[s])) for s in order]
        targets: dict[str, list] = {}
        for link in links:
            targets.setdefault(link.dst[0], []).append(
                (link.dst[1], order.index(link.src[0]), sources[link.src[0]].index(link.src[1])))
        writes = [(inst[d], inst[d].handles([v for v, _, _ in picks]), [(i, j) for _, i, j in picks])
                  for d, picks in targets.items()]
        stages.append((reads, writes))

    by_instance: dict[str, list[str]] = {}
    for i, v in system.record:
        by_instance.setdefault(i, []).append(v)
    record = [(inst[i], inst[i].handles(vs)) for i, vs in by_instance.items()]
    columns = ["time"] + [f"{i}.{v}" for i, vs in by_instance.items() for v in vs]
    units = ["s"] + [system.instances[i].unit_of(v) for i, vs in by_instance.items() for v in vs]
    data = np.empty((n_steps + 1, len(columns)))
    stepping = list(inst.items())

    report_every = max(1, n_steps // 100)
    started = time.perf_counter()
    t = t0
    for n in range(n_steps + 1):
        t = t0 + n * h
        for reads, writes in stages:
            values = [i.get(handles) for i, handles in reads]
            for i, handles, picks in writes:
                i.set(handles, [values[a][b] for a, b in picks])
        row = [t]
        for i, handles in record:
            row += i.get(handles)
        data[n] = row
        if n == n_steps:
            break
        for name, i in stepping:
            i.do_step(t, h)
        if progress is not None and n % report_every == 0:
            progress(n / n_steps)
    wall = time.perf_counter() - started
    if progress is not None:
        progress(1.0)
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise SimulationError(columns[col].split(".")[0], float(data[row, 0]),
                              f"{columns[col]} is not finite ({data[row, col]})")
    return Result(columns, units, data, wall, n_steps)


def simulate(system: System, backend) -> tuple[Prepared, Result]:
    """Prepare, run and close: the whole co-simulation of ``system``."""
    prepared = prepare(system, backend)
    try:
        return prepared, run(prepared)
    finally:
        prepared.close()


__all__ = ["Location", "LineSetup", "Prepared", "Result", "prepare", "run", "simulate"]
