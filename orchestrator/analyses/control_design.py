"""Closed-loop analyses: Ziegler-Nichols and Powell/ISE tuning of the PID,
and the existence conditions of the VSS sliding plane (thesis Chapter III "Control Scheme",
Chapter IV "Control", Table I, Tables X-XI, eq 89-90).

The numerics here are plain functions of arrays (tested against analytic cases); the functions
that run co-simulations take a resolved :class:`~orchestrator.core.system.System` whose controller
is found by its interface (inputs ``reference`` and ``measurement``, output ``current``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.errors import Location, Problem, ScenarioError
from .response import ise, metrics

GAINS = ("Kp", "Ki", "Kd")


# ---------------------------------------------------------------------------------------------
# Ziegler-Nichols (transient-response method, Figure 12 and Table I)


@dataclass(frozen=True)
class ReactionCurve:
    """The steepest tangent of an open-loop step response (Figure 12)."""

    slope: float
    """R_s: the steepest slope per unit of the input step [unit of y / (s * unit of u)]."""
    delay: float
    """L_d: where the steepest tangent meets the initial value, after the step [s]."""
    time: float
    """Where the slope is steepest [s]."""
    value: float
    """The response there."""


def reaction_curve(t: np.ndarray, y: np.ndarray, step: float, t_step: float | None = None) -> ReactionCurve:
    """R_s and L_d of the response ``y`` to a step of size ``step`` applied at ``t_step``
    (default ``t[0]``): the steepest slope of ``y`` (central differences, signed so that the
    response moves the way the step pushes it) and its tangent's intercept with ``y[0]``."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if step == 0:
        raise ValueError("the step is zero")
    t_step = float(t[0]) if t_step is None else t_step
    if not (y[-1] - y[0]) / step > 0:
        raise ValueError(f"the response does not move in the direction of the step (it ends at {y[-1] - y[0]:+.4g} "
                         f"from its start after a step of {step:+.4g}): no reaction curve (is the loop's sign right?)")
    slope = np.gradient(y, t) / step
    after = t >= t_step
    k = int(np.nonzero(after)[0][np.argmax(slope[after])])
    if not slope[k] > 0:
        raise ValueError("the response does not move in the direction of the step: no reaction curve "
                         "(is the loop's sign right?)")
    crossing = t[k] - (y[k] - y[0]) / (slope[k] * step)
    return ReactionCurve(float(slope[k]), float(crossing - t_step), float(t[k]), float(y[k]))


def ziegler_nichols(curve: ReactionCurve) -> dict[str, dict[str, float]]:
    """Table I: P, PI and PID gains from R_s and L_d (continuous gains: Ki = Kp/Ti, Kd = Kp Td)."""
    R, L = curve.slope, curve.delay
    if not L > 0:
        raise ValueError(f"the reaction curve's delay L_d = {L:g} s is not positive: Table I needs a delay "
                         f"(the response starts as steeply as it ever rises)")
    return {
        "P": {"Kp": 1.0 / (R * L), "Ki": 0.0, "Kd": 0.0},
        "PI": {"Kp": 0.9 / (R * L), "Ki": 0.3 / (R * L**2), "Kd": 0.0},
        "PID": {"Kp": 1.2 / (R * L), "Ki": 0.6 / (R * L**2), "Kd": 0.6 / R},
    }


# ---------------------------------------------------------------------------------------------
# VSS existence conditions (eq 89-90)


@dataclass(frozen=True)
class Condition:
    """One existence condition of the sliding plane."""

    equation: str
    text: str
    holds: bool
    value: float
    bound: float


def plant_coefficients(numerator: list[float], denominator: list[float], order: int) -> tuple[float, list[float]]:
    """``b`` and ``a_1..a_n`` of a plant ``b / (s^n + a_n s^(n-1) + ... + a_1)``, n = ``order``
    (coefficients highest power first, as scipy.signal has them). A numerator with zeros is
    reduced to its value at s = 0, i.e. the zeros are ignored (eq 86 has none)."""
    den = np.trim_zeros(np.asarray(denominator, dtype=float), "f")
    num = np.trim_zeros(np.asarray(numerator, dtype=float), "f")
    if len(den) != order + 1:
        raise ValueError(f"the plant's denominator has degree {len(den) - 1}, but the sliding plane has order "
                         f"{order}: eq 86 needs a plant of the same order as the error states")
    if len(num) == 0 or num[-1] == 0:
        raise ValueError("the plant's numerator is zero at s = 0 (a zero at the origin): eq 86 has no zeros")
    b = float(num[-1] / den[0])
    return b, [float(a) for a in (den / den[0])[::-1][:-1]]  # a_1 (the constant term) .. a_n


def sliding_conditions(c: list[float], alpha: list[float], beta: list[float], b: float,
                       a: list[float]) -> list[Condition]:
    """Eq 89-90 for the error system ``x_n' = -sum a_i x_i - b u`` (x1 = r - y with a plant
    ``y = b / (s^n + a_n s^(n-1) + ... + a_1) u``), sliding plane ``sigma = sum c_i x_i``,
    ``c_n = 1``, and the control ``u = sum_{i<=k} psi_i x_i``.

    On sigma = 0, ``sigma' = sum_{i<n} x_i (gamma_i - b psi_i)`` with ``gamma_i = c_{i-1} - a_i
    - c_i (c_{n-1} - a_n)``, ``c_0 = 0``; sigma sigma' < 0 needs ``b alpha_i > gamma_i`` and
    ``b beta_i < gamma_i`` for the switched states (eq 89) and ``gamma_i = 0`` for the others
    (eq 90). The thesis writes eq 86 with ``+u`` and eq 89 with ``alpha_i >= gamma_i``; the
    two do not agree in sign (with ``+u`` the inequalities reverse). With x1 = r - y a positive
    current lowers x1, so ``-b u`` is right, and eq 89 then holds as the thesis states it (for
    b = 1). Equality is the boundary of the sliding region; strict inequalities are checked.
    """
    n = len(a)
    cs = list(c) + [1.0]
    if len(cs) != n:
        raise ValueError(f"{n} plant coefficients but a sliding plane of order {len(cs)}")
    k = len(alpha)
    conditions = []
    if k > n - 1:
        conditions.append(Condition("eq 88", f"a switching gain on x{n} (k = {k}) is outside eq 88's k <= n - 1 = "
                                              f"{n - 1}; eq 89-90 do not cover it", False, float(k), float(n - 1)))
        k = n - 1
    for i in range(1, n):
        c_prev = cs[i - 2] if i >= 2 else 0.0
        gamma = c_prev - a[i - 1] - cs[i - 1] * (cs[n - 2] - a[n - 1])
        if i <= k:
            conditions.append(Condition("eq 89", f"b alpha{i} > gamma{i}", b * alpha[i - 1] > gamma,
                                        b * alpha[i - 1], gamma))
            conditions.append(Condition("eq 89", f"b beta{i} < gamma{i}", b * beta[i - 1] < gamma,
                                        b * beta[i - 1], gamma))
        else:
            tol = 1e-9 * max(1.0, abs(c_prev), abs(a[i - 1]), abs(cs[i - 1] * (cs[n - 2] - a[n - 1])))
            conditions.append(Condition("eq 90", f"gamma{i} = 0 (x{i} has no switching gain)", abs(gamma) <= tol,
                                        gamma, 0.0))
    return conditions


# ---------------------------------------------------------------------------------------------
# The controller in a system, and co-simulations with changed gains


@dataclass(frozen=True)
class Loop:
    """Where a system's controller is and what it is connected to."""

    controller: str
    reference: tuple[str, str]
    """The output that drives the controller's reference."""
    measurement: tuple[str, str]
    """The output that drives its measurement."""

    @property
    def current(self) -> tuple[str, str]:
        return (self.controller, "current")


def controllers(system) -> list[str]:
    """The instances that are controllers: inputs ``reference`` and ``measurement``, output ``current``."""
    return [name for name, inst in system.instances.items()
            if {"reference", "measurement"} <= set(inst.type.inputs) and "current" in inst.type.outputs]


def find_loop(system, controller: str | None = None, where: str = "--controller") -> Loop:
    """The loop of ``controller`` (or of the system's only controller)."""
    candidates = controllers(system)
    if controller is None:
        if len(candidates) != 1:
            what = "no controller" if not candidates else f"{len(candidates)} controllers ({', '.join(candidates)})"
            raise ScenarioError([Problem(Location(str(system.scenario.path), None, where),
                                         f"the scenario has {what}; a closed-loop analysis needs one "
                                         f"{'(choose it with --controller)' if candidates else ''}".rstrip())])
        controller = candidates[0]
    elif controller not in candidates:
        raise ScenarioError([Problem(Location(where, None, controller),
                                     f"{controller!r} is not a controller in the scenario; controllers: "
                                     f"{', '.join(candidates) or 'none'}")])
    drivers = {link.dst: link.src for link in system.links}
    missing = [v for v in ("reference", "measurement") if (controller, v) not in drivers]
    if missing:
        raise ScenarioError([Problem(system.instances[controller].where,
                                     f"{controller}.{' and '.join(missing)} not connected; a closed loop needs the "
                                     f"reference and the measurement connected")])
    return Loop(controller, drivers[(controller, "reference")], drivers[(controller, "measurement")])


@dataclass
class Evaluation:
    """One closed-loop co-simulation and its figures."""

    gains: dict[str, float]
    figures: dict
    status: str = "ok"
    error: str = ""
    result: object = None


def evaluate(system, loop: Loop, changes: dict[tuple[str, str], object], backend: str = "fmu",
             keep: bool = False) -> Evaluation:
    """Run ``system`` with ``changes`` and measure the loop; a failed run is an evaluation with
    status ``failed`` (its ISE is infinite), never an exception."""
    from ..core import runner
    from ..core.errors import SimulationError

    gains = {p: float(v) for (i, p), v in changes.items() if i == loop.controller}
    try:
        run = system.with_parameters(changes).recording([loop.reference, loop.measurement, loop.current])
        _, result = runner.simulate(run, backend)
    except (SimulationError, ScenarioError) as e:  # a gain outside the model description's bounds too
        return Evaluation(gains, {"ise": math.inf}, "failed", " | ".join(str(e).splitlines()))
    t = result.time
    r, y, u = (result[".".join(ref)] for ref in (loop.reference, loop.measurement, loop.current))
    try:
        figures = metrics(t, r, y, u)
    except ValueError as e:
        return Evaluation(gains, {"ise": ise(t, r, y)}, "failed", str(e), result if keep else None)
    return Evaluation(gains, figures, result=result if keep else None)


def open_loop_step(system, loop: Loop, current: float, backend: str = "fmu"):
    """The open-loop response to a ``current`` step at the start: the controller with zero gains
    and ``current`` as its offset (so nothing else in the scenario changes)."""
    from ..core import runner

    changes = {(loop.controller, g): 0.0 for g in GAINS}
    changes[(loop.controller, "offset")] = current
    run = system.with_parameters(changes).recording([loop.measurement, loop.current])
    _, result = runner.simulate(run, backend)
    return result.time, result[".".join(loop.measurement)]


@dataclass(frozen=True)
class EvaluationTask:
    """One evaluation of a gain set, for a worker process: ``task(gains)`` runs ``system`` (sent
    to the worker whole, resolved) with the controller's gains changed; never raises (a failure
    is a failed evaluation)."""

    system: object
    controller: str
    backend: str = "fmu"

    def __call__(self, gains: dict[str, float]) -> Evaluation:
        try:
            loop = find_loop(self.system, self.controller)
            return evaluate(self.system, loop, {(self.controller, g): v for g, v in gains.items()}, self.backend)
        except Exception as e:  # noqa: BLE001 - reported as the evaluation's error
            return Evaluation(dict(gains), {"ise": math.inf}, "failed", " | ".join(str(e).splitlines()))


Batch = Callable[[list[dict[str, float]]], list[Evaluation]]
"""Evaluates several gain sets (independent co-simulations), e.g. on Dask workers."""

SEED_FACTORS = (1 / 3, 1.0, 3.0)
"""Grid seeding: each free gain at these multiples of its start (of Ziegler-Nichols' if zero)."""


@dataclass
class Tuning:
    """What ``tune`` found."""

    reaction: ReactionCurve | None
    step_current: float
    ziegler_nichols: dict[str, Evaluation]
    start: Evaluation | None
    history: list[Evaluation]
    best: Evaluation | None
    message: str = ""
    seeds: list[Evaluation] = dataclasses.field(default_factory=list)


def tune(system, loop: Loop, method: str, step_current: float, start: dict[str, float] | None = None,
         ftol: float = 0.01, max_evaluations: int = 200, backend: str = "fmu",
         progress: Callable[[Evaluation], None] | None = None, params: tuple[str, ...] = GAINS,
         batch: Batch | None = None, seed_grid: bool = False) -> Tuning:
    """Ziegler-Nichols gains from the open-loop step response (always, for comparison) and, for
    ``method == "powell"``, Powell's minimisation of the ISE over the gains ``params`` (all of
    Kp, Ki, Kd by default; the others stay at their start), each evaluation a co-simulation, from
    ``start`` (default: the Ziegler-Nichols PID gains).

    The gains are scaled by the starting gains (Ziegler-Nichols' where a start is zero), so that
    Powell's unit first steps move each gain by its own size; ``ftol`` is the relative change
    of the ISE at which Powell stops (the thesis used 0.01, Appendix L).

    Independent evaluations (the three Ziegler-Nichols closed loops, and with ``seed_grid`` a
    grid of ``SEED_FACTORS`` around the start from whose best Powell then starts) go through
    ``batch`` (default: one after the other, here).
    """
    def serial(gain_sets):
        return [evaluate(system, loop, {(loop.controller, g): v for g, v in gains.items()}, backend)
                for gains in gain_sets]

    run_batch = batch or serial
    t, y = open_loop_step(system, loop, step_current, backend)
    reaction = reaction_curve(t, y, step_current)
    zn_gains = ziegler_nichols(reaction)
    zn = dict(zip(zn_gains, run_batch(list(zn_gains.values()))))
    if method == "ziegler-nichols":
        best = min(zn.values(), key=lambda e: e.figures["ise"])
        return Tuning(reaction, step_current, zn, None, [], best)

    x0 = dict(start) if start is not None else dict(zn["PID"].gains)
    free = [g for g in GAINS if g in params]
    seeds: list[Evaluation] = []
    if seed_grid:
        seeds = run_batch([{**x0, **gains} for gains in _seed_grid(x0, zn["PID"].gains, free)])
        if progress is not None:
            for ev in seeds:
                progress(ev)
        ok = [e for e in seeds if e.status == "ok"]
        if ok:
            x0 = dict(min(ok, key=lambda e: e.figures["ise"]).gains)
    history, message = _powell(lambda gains: evaluate(system, loop, {(loop.controller, g): v
                                                                     for g, v in gains.items()}, backend),
                               x0, zn["PID"].gains, free, ftol, max_evaluations, progress)
    ok = [e for e in history if e.status == "ok"]
    best = min(ok, key=lambda e: e.figures["ise"]) if ok else None
    return Tuning(reaction, step_current, zn, history[0], history, best, message, seeds)


def _seed_grid(x0: dict[str, float], zn_pid: dict[str, float], free: list[str]) -> list[dict[str, float]]:
    """The free gains at every combination of :data:`SEED_FACTORS` times their start (Ziegler-Nichols'
    PID gain where the start is zero)."""
    from itertools import product

    base = {g: x0[g] or zn_pid[g] for g in free}
    return [{g: f * base[g] for g, f in zip(free, factors)} for factors in product(SEED_FACTORS, repeat=len(free))]


def _powell(run: Callable[[dict[str, float]], Evaluation], x0: dict[str, float], zn_pid: dict[str, float],
            free: list[str], ftol: float, max_evaluations: int,
            progress: Callable[[Evaluation], None] | None) -> tuple[list[Evaluation], str]:
    """Powell's minimisation of the ISE over the ``free`` gains from ``x0``, scaled by their start
    (Ziegler-Nichols' where it is zero); every evaluation in order, and scipy's message."""
    from scipy.optimize import minimize

    scale = np.array([abs(x0[g]) or abs(zn_pid[g]) or 1.0 for g in free])
    history: list[Evaluation] = []
    cache: dict[tuple, float] = {}
    worst = [0.0]

    def cost(x: np.ndarray) -> float:
        gains = {**{g: float(x0[g]) for g in GAINS}, **{g: float(v) for g, v in zip(free, x * scale)}}
        key = tuple(gains.values())
        if key in cache:
            return cache[key]
        ev = run(gains)
        history.append(ev)
        if progress is not None:
            progress(ev)
        j = ev.figures["ise"]
        if math.isfinite(j):
            worst[0] = max(worst[0], j)
        else:  # a failed run costs more than any run that completed (Powell needs finite values)
            j = 10.0 * worst[0] + 1.0
        cache[key] = j
        return j

    x_start = np.array([x0[g] for g in free]) / scale
    cost(x_start)
    found = minimize(cost, x_start, method="Powell",
                     options={"ftol": ftol, "xtol": 1e-3, "maxfev": max_evaluations, "disp": False})
    return history, str(found.message)


def vss_conditions(params: dict, numerator: list[float], denominator: list[float]) -> list[Condition]:
    """Eq 89-90 for a VSS controller's parameters (SI, as in the resolved system) and a plant
    ``numerator / denominator`` from the current to the measurement (SI)."""
    order = int(params["order"])
    b, a = plant_coefficients(numerator, denominator, order)
    c = [params["c1"]] + ([params["c2"]] if order == 3 else [])
    alpha, beta = [params["alpha1"]], [params["beta1"]]
    if params.get("alpha2", 0.0) or params.get("beta2", 0.0):
        alpha.append(params["alpha2"])
        beta.append(params["beta2"])
    return sliding_conditions(c, alpha, beta, b, a)


def plant_for(measurement_unit, numerator: list[float], denominator: list[float], model_unit) -> tuple[list, list, str]:
    """The plant to ``measurement_unit`` from a model to ``model_unit`` per A: the same if the
    units agree, integrated once (denominator times s) for a velocity model and a position loop."""
    if model_unit is None or measurement_unit is None or model_unit.same_dimension(measurement_unit):
        return list(numerator), list(denominator), ""
    exps = dict(model_unit.exponents)
    target = dict(measurement_unit.exponents)
    exps["s"] = exps.get("s", 0) + 1
    if {k: v for k, v in exps.items() if v} == {k: v for k, v in target.items() if v}:
        return list(numerator), list(denominator) + [0.0], "integrated once (a velocity model, a position loop)"
    raise ValueError(f"the model's output is in {model_unit.name} per A, but the controller measures "
                     f"{measurement_unit.name}: give a model of the measured variable")
