"""The co-simulation master: set-up at the Courant step, then a Jacobi loop (DESIGN sections 2, 3).

Set-up (:func:`prepare`): instantiate every component, set its parameters, and choose the step
(:mod:`orchestrator.core.courant`: ``step: auto`` takes the lines' smallest natural step, and a
line whose sections are 0 takes its sections from the step); every component with a
``time_step`` parameter is set to it.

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

from . import fmi_stepping, interrupt, stepping
from .backend import Backend, ComponentInstance
from .courant import WAVE_SPEED_WARNING, LineSetup, check_work, choose_step
from .errors import InitializationFailed, Problem, ScenarioError
from .exchange import exchange_plan
from .recording import MemoryRecorder
from .system import System

STEP_CHECK_TOLERANCE = 1e-9
"""Relative tolerance of the check that every fixed-step component runs at the master's step."""
REPORT_EVERY = 512
"""Steps between two progress reports (and interrupt checks are every step)."""
@dataclass
class Prepared:
    """A system with its instances initialised and the step chosen: ``step`` ``h`` [s], ``n_steps``
    steps, ``instances`` and ``lines`` (:class:`LineSetup`) by name."""

    system: System
    backend: Backend
    instances: dict[str, ComponentInstance]
    step: float
    n_steps: int
    lines: dict[str, LineSetup]
    parameters: dict[str, dict]
    """Every parameter of every instance as set, SI."""
    output_every: int = 1
    """Record every this many communication points (``output_interval``), and the last."""
    warnings: list[str] = field(default_factory=list)
    """What the set-up found questionable but ran (a wave-speed deviation above 1 %)."""

    @property
    def rows(self) -> int:
        """Recorded rows: every ``output_every``-th communication point, and the last."""
        return self.n_steps // self.output_every + 1 + (1 if self.n_steps % self.output_every else 0)

    def close(self) -> None:
        """Close every instance, then the backend (signals held until it is done)."""
        with interrupt.shielded():
            for inst in self.instances.values():
                inst.close()
            self.backend.close()


@dataclass
class Result:
    """Recorded values: ``data[:, 0]`` is time [s], column ``j`` is ``columns[j]`` [SI], in ``units[j]``."""

    columns: list[str]
    units: list[str]
    data: np.ndarray
    """The record; for a record streamed to a file (``streamed_to``), the copy for the plot."""
    wall_time: float
    n_steps: int
    rows: int = 0
    streamed_to: object = None
    """The ``results.csv`` the rows were written to as they came (:class:`~orchestrator.core.recording.CsvRecorder`)."""
    output_every: int = 1
    warnings: list[str] = field(default_factory=list)
    """The set-up's warnings and those the components logged (a pressure below vacuum)."""

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, self.columns.index(column)]

    @property
    def time(self) -> np.ndarray:
        """The time column [s]."""
        return self.data[:, 0]


def prepare(system: System, backend: Backend) -> Prepared:
    """Instantiate and initialise every component of ``system`` with ``backend``.

    Returns
    -------
    Prepared
        At the chosen step; :meth:`Prepared.close` it after the run (on failure here, it is closed).

    Raises
    ------
    ScenarioError
        Rejected parameters, a step that cannot be chosen, a run longer than ``max_steps``.
    """
    instances = {}
    with interrupt.shielded():
        try:
            for name, inst in system.instances.items():
                instances[name] = backend.instantiate(inst)
                interrupt.check()
            return _initialise(system, backend, instances)
        except BaseException:
            for inst in instances.values():
                inst.close()
            backend.close()
            raise


def _initialise(system: System, backend: Backend, instances: dict[str, ComponentInstance]) -> Prepared:
    parameters = {}
    for name, inst in system.instances.items():
        values = dict(inst.parameters)
        if inst.type.fixed_step:  # the step comes later; sections too where the scenario leaves them at 0
            values = {k: v for k, v in values.items() if k != "time_step" and not (k == "sections" and not v)}
        instances[name].set_parameters(values)
        instances[name].enter_initialization(system.start_time, system.stop_time)
        parameters[name] = dict(inst.parameters)

    travel = {name: instances[name].calculated("wave_travel_time")
              for name, inst in system.instances.items() if inst.type.is_line}
    step, setups = choose_step(system, travel)
    n_steps = check_work(system, step)
    for name, setup in setups.items():
        instances[name].set_parameters({"sections": setup.sections, "time_step": step})
        parameters[name].update(sections=setup.sections, time_step=step)
    for name, inst in system.instances.items():
        if inst.type.fixed_step and not inst.type.is_line:
            instances[name].set_parameters({"time_step": step})
            parameters[name]["time_step"] = step
    _initialise_in_order(system, instances)
    for name, inst in system.instances.items():
        if inst.type.fixed_step:
            needed = instances[name].calculated("communication_step")
            if not abs(needed - step) <= STEP_CHECK_TOLERANCE * step:
                raise ScenarioError([Problem(inst.where, f"{name} needs a step of {needed:.9g} s, the master uses "
                                                         f"{step:.9g} s")])
    output_every, warnings = _recording_and_warnings(system, step, setups)
    return Prepared(system, backend, instances, step, n_steps, setups, parameters, output_every, warnings)


def _initialise_in_order(system: System, instances: dict[str, ComponentInstance]) -> None:
    """Leave initialisation mode, each instance after those it takes inputs from
    (:func:`initialisation_order`); every rejected parameter of every instance at once."""
    problems: list[Problem] = []
    done: set[str] = set()
    for name in initialisation_order(system):
        interrupt.check()
        inst = system.instances[name]
        # Inputs from components already initialised, so that the start outputs agree with them.
        for link in system.links:
            if link.dst[0] == name and link.src[0] in done:
                source = instances[link.src[0]]
                instances[name].set(instances[name].handles([link.dst[1]]), source.get(source.handles([link.src[1]])))
        try:
            instances[name].initialize()
            done.add(name)
        except InitializationFailed as e:
            for pname, message in e.problems:
                where = inst.location_of(pname) if pname else inst.where
                if pname in ("sections", "time_step") and pname not in inst.given:
                    where = system.scenario.step.where
                problems.append(Problem(where, f"{name} ({inst.type.name}) rejects {message}"))
    if problems:
        raise ScenarioError(problems)


def _recording_and_warnings(system: System, step: float, setups: dict) -> tuple[int, list[str]]:
    """Record every how many steps, and the warnings of the set-up (an output interval that is not
    a whole number of steps, a wave speed off ``c0``)."""
    output_every, warnings = 1, []
    if system.output_interval is not None:
        output_every = max(1, round(system.output_interval / step))
        if abs(output_every * step / system.output_interval - 1) > 0.01:
            warnings.append(f"output_interval = {system.output_interval:.6g} s is not a whole number of steps of "
                            f"{step:.6g} s: every {output_every} step{'s' if output_every > 1 else ''} "
                            f"({output_every * step:.6g} s) is recorded")
    for name, s in setups.items():
        if math.isfinite(s.wave_speed_deviation) and abs(s.wave_speed_deviation) > WAVE_SPEED_WARNING:
            warnings.append(f"{name}: the wave speed is {100 * s.wave_speed_deviation:+.1f} % off c0 with "
                            f"{s.sections} sections at the step of {step:.6g} s (its natural step is "
                            f"{s.wave_travel_time / s.sections:.6g} s); 'step: auto' or sections = "
                            f"{max(1, round(s.wave_travel_time / step))} bring it within 1 %")
    return output_every, warnings


def initialisation_order(system: System) -> list[str]:
    """Every instance name, in the order they leave initialisation mode: C-type components first
    (their start waves depend on their own state only), then the others, each after the components
    that feed its inputs where that order exists."""
    order = [n for n, i in system.instances.items() if "C" in i.type.ports.values()]
    rest = [n for n in system.instances if n not in order]
    feeds = {n: {l.src[0] for l in system.links if l.dst[0] == n} for n in rest}
    while rest:
        ready = [n for n in rest if feeds[n] <= set(order) | {n}] or rest[:1]
        order += ready
        rest = [n for n in rest if n not in ready]
    return order


def run(prepared: Prepared, progress: Callable[[float, float], None] | None = None,
        recorder=None) -> Result:
    """Co-simulate ``prepared`` from its start to its stop time.

    Parameters
    ----------
    prepared : Prepared
    progress : callable, optional
        ``progress(done, total)`` gets the simulated time done and the whole [s] every few hundred steps.
    recorder : optional
        Takes the recorded rows (default: :class:`~orchestrator.core.recording.MemoryRecorder`).

    Returns
    -------
    Result

    Raises
    ------
    ~orchestrator.core.errors.SimulationError
        If an instance fails, or a recorded value is not finite.
    ScenarioError
        If the record would not fit in memory.
    ~orchestrator.core.interrupt.Interrupted
        A SIGINT or SIGTERM ends the run between two steps, with the time reached.
    """
    system = prepared.system
    plan, final_reads, columns, units = exchange_plan(system, prepared.instances)
    recorder = recorder if recorder is not None else MemoryRecorder()
    try:
        recorder.start(columns, units, prepared.rows)
    except MemoryError as e:
        raise ScenarioError([Problem(system.scenario.stop_time.where,
                                     f"{e}; record fewer rows with output_interval, or fewer variables")]) from None
    started = time.perf_counter()
    try:
        with interrupt.shielded():
            _steps(prepared, plan, final_reads, len(columns), recorder, progress)
        data = recorder.finish()
    except BaseException:
        abort = getattr(recorder, "abort", None)
        if abort is not None:
            abort()
        raise
    wall = time.perf_counter() - started
    total = prepared.n_steps * prepared.step
    if progress is not None:
        progress(total, total)
    warnings = list(prepared.warnings)
    for name, i in prepared.instances.items():
        warnings += [f"{name}: {w}" for w in i.warnings]
    return Result(columns, units, data, wall, prepared.n_steps, prepared.rows, recorder.streamed_to,
                  prepared.output_every, warnings)


def _steps(prepared: Prepared, plan, final_reads, width: int, recorder, progress) -> None:
    """The Jacobi loop: at each communication point the exchange stages in order, the recorded
    row, then every instance steps from the same values (DESIGN section 3)."""
    compiled = stepping.compiled_plan(plan, final_reads, list(prepared.instances.values()))
    if compiled is not None:
        _compiled_steps(prepared, compiled, width, recorder, progress)
        return
    if fmi_stepping.COMPILED and all(hasattr(i, "fmi_calls") for i in prepared.instances.values()):
        _fmi_steps(prepared, fmi_stepping.FmiPlan(plan, final_reads, list(prepared.instances.values())), width,
                   recorder, progress)
        return
    system = prepared.system
    h, n_steps, t0 = prepared.step, prepared.n_steps, system.start_time
    every = prepared.output_every
    instances = list(prepared.instances.values())
    total = n_steps * h
    pending = interrupt.state
    row = [0.0] * width
    for n in range(n_steps + 1):
        t = t0 + n * h
        row[0] = t
        keep = n % every == 0 or n == n_steps
        for reads, writes, recorded in plan:
            values = [i.get(handles) for i, handles in reads]
            for i, handles, picks in writes:
                i.set(handles, [values[a][b] for a, b in picks])
            if keep:
                for column, a, b in recorded:
                    row[column] = values[a][b]
        if keep:
            for i, handles, recorded in final_reads:
                values = i.get(handles)
                for column, b in recorded:
                    row[column] = values[b]
            recorder.add(row)
        if n == n_steps:
            break
        for i in instances:
            i.do_step(t, h)
        if pending.pending is not None:
            interrupt.check(t + h, system.stop_time)
        if progress is not None and n % REPORT_EVERY == 0:
            progress(n * h, total)


def _compiled_steps(prepared: Prepared, plan: stepping.Plan, width: int, recorder, progress) -> None:
    """:func:`_steps` by the compiled loop (:mod:`orchestrator.core.stepping`), in blocks that end
    where the Python loop reports progress; between blocks interrupts and progress, and where a
    kernel returns a code, that instance's ``after_kernel`` before the block resumes."""
    system = prepared.system
    h, n_steps, t0, every = prepared.step, prepared.n_steps, system.start_time, prepared.output_every
    instances = list(prepared.instances.values())
    rows = np.empty((REPORT_EVERY + 1, width))
    first, resume = 0, 0
    while first <= n_steps:
        last = _block_end(first, n_steps)
        point, stopped, code, filled = stepping.run_block(plan, rows, t0, h, first, last, n_steps, every, resume)
        if filled:
            recorder.add_rows(rows[:filled])
        if code == -1:  # stepped on several threads: every instance's code, in order
            for i, c in enumerate(plan.codes):
                if c:
                    instances[i].after_kernel(int(c), t0 + point * h, h)
            code, point, last = 0, point + 1, point
        elif code:
            instances[stopped].after_kernel(code, t0 + point * h, h)
            first, resume = point, stopped + 1
            continue
        first, resume = point, 0
        if point > n_steps:
            break
        _between_blocks(prepared, point, last, progress)


def _block_end(first: int, n_steps: int) -> int:
    """The last point of the compiled loops' block from ``first``: blocks end where the Python loop
    reports progress (every :data:`REPORT_EVERY` points), and at the run's end."""
    return first if first % REPORT_EVERY == 0 else min(n_steps, (first // REPORT_EVERY + 1) * REPORT_EVERY)


def _between_blocks(prepared: Prepared, point: int, last: int, progress) -> None:
    """After a compiled block up to ``last``: a pending signal ends the run at ``point``, and the
    progress is reported where the Python loop reports it."""
    h, system = prepared.step, prepared.system
    if interrupt.state.pending is not None:
        interrupt.check(system.start_time + point * h, system.stop_time)
    if progress is not None and last % REPORT_EVERY == 0:
        progress(last * h, prepared.n_steps * h)


def _fmi_steps(prepared: Prepared, plan, width: int, recorder, progress) -> None:
    """:func:`_steps` by the FMI loop compiled (:mod:`orchestrator.core.fmi_stepping`), in the
    blocks of :func:`_compiled_steps`; a call that fails raises its instance's error."""
    system = prepared.system
    h, n_steps, t0, every = prepared.step, prepared.n_steps, system.start_time, prepared.output_every
    instances = list(prepared.instances.values())
    rows = np.empty((REPORT_EVERY + 1, width))
    first = 0
    while first <= n_steps:
        last = _block_end(first, n_steps)
        point, failed, what, status, filled = fmi_stepping.run_block(plan, rows, t0, h, first, last, n_steps, every)
        if filled:
            recorder.add_rows(rows[:filled])
        if what == fmi_stepping.STEP:
            instances[failed].step_failed(status, t0 + point * h)
        elif what:
            instances[failed].call_failed("fmi2GetReal" if what == fmi_stepping.GET else "fmi2SetReal", status)
        first = point
        if point > n_steps:
            break
        _between_blocks(prepared, point, last, progress)


__all__ = ["LineSetup", "Prepared", "Result", "prepare", "run"]
