"""The Courant step (DESIGN section 3): the master's step, each line's sections, and the work they make.

- ``step: auto``: ``h`` is the smallest natural step of the lines, ``wave_travel_time /
  sections`` (sections 4 where the scenario leaves them at 0). Every line whose sections are 0
  then gets ``N = max(1, round(wave_travel_time / h))``; the line keeps its capacitance exact
  and reports the wave-speed deviation ``wave_travel_time/(N h) - 1``.
- an explicit step: every line with sections 0 gets ``N = round(wave_travel_time / h)``,
  which must be at least 1.

:func:`choose_step` is the rule, from the lines' wave travel times; the master takes them from
its instances (:mod:`orchestrator.core.master`), :func:`estimated_steps` from the lines' declared
parameters, for an estimate of a run's work before anything is instantiated (a sweep's points).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from models.constants import SECTIONS

from .errors import Problem, ScenarioError
from .system import System

WAVE_SPEED_WARNING = 0.01
"""A line whose effective wave speed is further than this fraction off ``c0`` gets a warning."""
TYPICAL_STEPS_PER_SECOND = 8000
"""Roughly how many steps per wall second the servo system runs through the FMUs (README,
Speed): for the estimate in the message that refuses a run longer than ``max_steps``."""


@dataclass
class LineSetup:
    """How a line was set up: what the run metadata reports.

    Attributes
    ----------
    sections : int
        ``N``, the sections it runs with.
    wave_travel_time, communication_step : float
        ``L/c0`` and the master's step ``h`` [s].
    wave_speed_deviation : float
        ``wave_travel_time/(N h) - 1``; NaN for a line with non-physical parameters.
    sections_chosen : bool
        ``N`` was chosen from the step (the scenario left sections at 0).
    """

    sections: int
    wave_travel_time: float
    communication_step: float
    wave_speed_deviation: float
    sections_chosen: bool


def auto_step(system: System, travel: dict[str, float]) -> float:
    """The step of ``step: auto``: the smallest natural step ``L/(N c0)`` of ``system``'s lines with
    a positive travel time (``travel`` [s] by instance name); 1 s where there is none."""
    natural = [t / (system.instances[name].parameters["sections"] or SECTIONS) for name, t in travel.items()
               if math.isfinite(t) and t > 0]
    return min(natural, default=1.0)


def estimated_steps(system: System) -> float:
    """The communication steps of ``system``'s run, without instantiating anything: its span over
    the step :func:`choose_step` would take, the lines' travel times from their declared parameters
    (:class:`models.LineParameters`); 0 where that is not known (the set-up then says why)."""
    from dataclasses import fields

    from models import LineParameters

    names = {f.name for f in fields(LineParameters)}
    travel = {}
    for name, inst in system.instances.items():
        if inst.type.is_line:
            try:
                line = LineParameters(**{k: v for k, v in inst.parameters.items() if k in names})
                travel[name] = line.wave_travel_time
            except (ArithmeticError, TypeError, ValueError):
                travel[name] = math.nan
    if system.step is None and not travel:
        return 0.0
    step = system.step if system.step is not None else auto_step(system, travel)
    steps = (system.stop_time - system.start_time) / step
    return steps if math.isfinite(steps) else 0.0


def step_count(system: System, step: float) -> int:
    """The master's steps from the start to the stop time, the last one ending at or after it
    (a stop time within 1e-9 of a step of a whole number of steps is that number)."""
    return max(1, math.ceil((system.stop_time - system.start_time) / step - 1e-9))


def check_work(system: System, step: float) -> int:
    """The number of steps, if the scenario allows that many (``max_steps``): refused before any
    component allocates its state or any record is allocated."""
    span = system.stop_time - system.start_time
    steps = span / step
    if not math.isfinite(steps):
        raise ScenarioError([Problem(system.scenario.stop_time.where,
                                     f"stop_time = {system.stop_time:.6g} s at the step of {step:.6g} s is more steps "
                                     f"than can be counted: the step is far too short (with 'step: auto', a line's "
                                     f"L/(N c0); check the lines' lengths and sections)")])
    if steps > system.max_steps:
        shown = f"{steps:.4g}" if steps >= 1e9 else f"{math.ceil(steps):,}".replace(",", " ")
        hours = steps / TYPICAL_STEPS_PER_SECOND / 3600
        took = f"{hours:.3g} h" if hours >= 1 else f"{hours * 60:.3g} min"
        ask = min(10 ** 15, math.ceil(steps * 1.001))
        raise ScenarioError([Problem(system.scenario.stop_time.where,
                                     f"stop_time = {system.stop_time:.6g} s at the step of {step:.6g} s is {shown} "
                                     f"steps, more than max_steps = {system.max_steps} (roughly {took} at "
                                     f"{TYPICAL_STEPS_PER_SECOND} steps/s); shorten the run, or run it on purpose "
                                     f"with 'max_steps: {ask}' in the scenario or --set max_steps={ask} "
                                     f"(with output_interval to record fewer rows)")])
    return step_count(system, step)


def choose_step(system: System, travel: dict[str, float]) -> tuple[float, dict[str, LineSetup]]:
    """The master's step and each line's sections (see the module docstring).

    Parameters
    ----------
    system : System
        The resolved scenario.
    travel : dict of str to float
        Each line's wave travel time ``L/c0`` [s], by instance name.

    A line whose wave travel time is not a positive number has non-physical parameters; it is
    left to its own initialisation to say which, so it gets one section here.
    """
    lines = {name: inst for name, inst in system.instances.items() if inst.type.is_line}
    valid = [n for n in lines if math.isfinite(travel[n]) and travel[n] > 0]
    step = system.step
    if step is None:
        if not lines:
            raise ScenarioError([Problem(system.scenario.step.where, "step: auto takes the step from the lines, and "
                                                                     "this scenario has none; give the step, e.g. "
                                                                     "'step: 57 us'")])
        step = auto_step(system, travel)
    problems, setups = [], {}
    for name, inst in lines.items():
        given = inst.parameters["sections"]
        if name not in valid:
            setups[name] = LineSetup(given or 1, travel[name], step, math.nan, not given)
            continue
        wanted = travel[name] / step
        if not given and wanted > inst.type.max_of("sections", math.inf):
            problems.append(Problem(system.scenario.step.where,
                                    f"step = {step:.6g} s would need {wanted:.4g} sections in {name} (wave travel "
                                    f"time {travel[name]:.6g} s), more than the Line's maximum of "
                                    f"{inst.type.max_of('sections', math.inf):g}; use a longer step or 'step: auto'"))
            continue
        n = given or max(0 if system.step is not None else 1, round(wanted))
        if n == 0:
            problems.append(Problem(system.scenario.step.where,
                                    f"step = {step:.6g} s is longer than twice the wave travel time of {name} "
                                    f"({travel[name]:.6g} s), which would leave it no section; use a step of at most "
                                    f"{travel[name]:.6g} s or 'step: auto'"))
            continue
        setups[name] = LineSetup(n, travel[name], step, travel[name] / (n * step) - 1.0, not given)
    if problems:
        raise ScenarioError(problems)
    return step, setups
