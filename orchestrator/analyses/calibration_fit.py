"""``orchestrate calibrate``'s computation: the physical parameters fitted to measured records.

The residual of a compared output (:mod:`orchestrator.analyses.calibration`) at each of its
record's samples ``t_i`` in its window is ``w (y(t_i - d) - m_i) / (range(m) sqrt(N))``: ``y`` the
co-simulated output, ``d`` the fitted delay (0 without one; ``y`` held at its first value before
the run's start), ``m`` the measured values in SI, ``w`` the weight. The sum of squares is then
``sum w^2 NRMSE^2``, each output's NRMSE its RMS error over the range of its measurement, so that
cases and outputs of any size weigh as their weights say.

``scipy.optimize.least_squares`` (trust region reflective, bounded) minimises it over each free
parameter mapped onto ``[0, 1]`` between its bounds, linearly or on a log scale. The Jacobian is
forward differences of ``DIFF`` on that scale (backward at the upper bound): one run per case and
parameter, all independent, in one batch (locally or on Dask workers); the delay's column costs
no run (the same curves, shifted). At the solution the covariance of the parameters is
``s^2 (J^T J)^-1`` with ``s^2`` the residuals' variance, ``2 cost / (m - n)``; a parameter's
standard error is the square root of its diagonal, mapped back to its unit, and the correlation
matrix is the covariance over the product of the errors. A parameter the records do not determine
(a singular ``J^T J``) has an infinite error and no correlation.

:func:`fit` returns a :class:`Fit`, the result as data; :mod:`orchestrator.analyses.calibration_report`
writes its files and figures.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.errors import Problem, ScenarioError, SimulationError
from ..core.interrupt import Interrupted
from .calibration import Calibration, Case, Free, checked
from .records import factor as factor_of

DIFF = 1e-3
"""The Jacobian's difference step on the [0, 1] scale of a parameter."""
FAILED_RESIDUAL = 10.0
"""A failed run's residuals, each this over sqrt(N): a cost far above any fit's, which the trust
region steps back from."""


@dataclass(frozen=True)
class Target:
    """A compared output resolved: its samples in the window, the measured values in SI."""

    case: str
    output: str
    column: str
    unit: str
    weight: float
    time: np.ndarray
    measured: np.ndarray

    @property
    def scale(self) -> float:
        """The range of the measurement, NRMSE's denominator."""
        return float(np.ptp(self.measured))


@dataclass(frozen=True)
class Setup:
    """A calibration resolved against its cases' systems: what :func:`fit` runs."""

    calibration: Calibration
    systems: dict
    targets: tuple[Target, ...]
    parameters: tuple[Free, ...]

    @property
    def free(self) -> tuple[Free, ...]:
        """Every value fitted: the parameters, then the delay if there is one."""
        delay = self.calibration.delay
        return self.parameters + ((delay,) if delay is not None else ())


def resolve(calibration: Calibration, fmu_dir=None, say=print) -> Setup:
    """Load each case's system (its changes, run to the end of its windows), check the parameters
    and outputs against it, and convert the records to SI; every problem at once."""
    from ..core import runner

    problems, systems, targets = [], {}, []
    for case in calibration.cases:
        try:
            system = runner.load(case.scenario, (), fmu_dir, say=say).with_parameters(case.changes)
            if system.stop_time < case.end:
                system = system.with_parameters({"stop_time": case.end})
        except ScenarioError as e:
            problems.extend(Problem(p.where, f"(case {case.label!r}) {p.message}") for p in e.problems)
            continue
        # the runs record the compared outputs only (each recorded variable costs every step)
        outputs = tuple(dict.fromkeys(tuple(c.output.split(".", 1)) for c in case.compared))
        systems[case.label] = dataclasses.replace(system, record=outputs)
        targets += _targets(case, system, problems)
    parameters = []
    for free in calibration.parameters:
        units = {_parameter_unit(s, free, target, label, problems) for label, s in systems.items()
                 for target in free.targets}
        if len(units) > 1 and None not in units:
            names = ", ".join(sorted(u.name for u in units))
            problems.append(Problem(free.where, f"{', '.join(free.targets)} have different units ({names}): one "
                                                f"value cannot set them"))
        elif len(units) == 1 and None not in units:
            converted = checked(free, units.pop(), problems)
            if converted is not None:
                parameters.append(converted)
    if problems:
        raise ScenarioError(problems)
    return Setup(calibration, systems, tuple(targets), tuple(parameters))


def _parameter_unit(system, free: Free, target: str, case: str, problems: list):
    instance, _, name = target.partition(".")
    inst = system.instances.get(instance)
    variable = inst.type.variables.get(name) if inst is not None else None
    if variable is None or variable.causality != "parameter" or variable.type != "Real":
        known = sorted(v.name for v in inst.type.variables.values()
                       if v.causality == "parameter" and v.type == "Real") if inst is not None else []
        what = (f"{inst.type.name} {instance!r} has no Real parameter {name!r}; its Real parameters: "
                f"{', '.join(known)}") if inst is not None else \
            f"no instance {instance!r}; the instances: {', '.join(system.instances)}"
        problems.append(Problem(free.where, f"(case {case!r}) {what}"))
        return None
    from ..core.units import Unit

    return inst.unit(name) or Unit("1")


def _targets(case: Case, system, problems: list) -> list[Target]:
    out = []
    for c in case.compared:
        instance, _, name = c.output.partition(".")
        inst = system.instances.get(instance)
        if inst is None or name not in inst.type.variables:
            problems.append(Problem(c.where, f"(case {case.label!r}) no variable {c.output!r} in "
                                             f"{case.scenario.name}"))
            continue
        unit = inst.unit(name)
        column_unit = case.record.units.get(c.column)
        if column_unit is None:
            problems.append(Problem(c.where, f"column {c.column!r} of {case.record.path.name} has no unit: write it "
                                             f"in its header ({c.column} [{unit.name if unit else '1'}]) or in the "
                                             f"record's units"))
            continue
        try:
            factor = factor_of(column_unit, unit, c.where) if unit is not None else 1.0
        except ScenarioError as e:
            problems.append(Problem(c.where, f"column {c.column!r} in {column_unit!r} against {c.output} in "
                                             f"{unit.name}: {e.problems[0].message}"))
            continue
        inside = (case.record.time >= c.window[0]) & (case.record.time <= c.window[1])
        measured = case.record.columns[c.column][inside] * factor
        target = Target(case.label, c.output, c.column, unit.name if unit else "1", c.weight,
                        case.record.time[inside], measured)
        if not target.scale > 0:
            problems.append(Problem(c.where, f"column {c.column!r} is constant in its window: nothing to fit to"))
            continue
        out.append(target)
    return out


@dataclass(frozen=True)
class CaseTask:
    """One run of a case with the fitted parameters set, for a worker: ``task(values)`` gives each
    compared output's ``(time, values)``, or the error as text; it never raises."""

    system: object
    outputs: tuple[str, ...]
    backend: str = "fmu"

    def __call__(self, values: dict[str, float]):
        from ..core import runner

        try:
            _, result = runner.simulate(self.system.with_parameters(values), self.backend)
            return {o: (np.asarray(result.time), np.asarray(result[o])) for o in self.outputs}
        except (SimulationError, ScenarioError) as e:
            from ..core import interrupt

            if interrupt.state.pending is not None:  # a signal an FMU saw first: the command's, not the run's
                raise Interrupted(interrupt.state.pending) from None
            return " | ".join(str(e).splitlines())


Batch = Callable[[list[tuple[str, dict]]], list]
"""Runs ``[(case, values), ...]`` (independent co-simulations) and gives each :class:`CaseTask`'s answer."""


def local_batch(setup: Setup, backend: str = "fmu") -> Batch:
    """A :data:`Batch` that runs in this process, one run after the other."""
    tasks = tasks_of(setup, backend)
    return lambda runs: [tasks[case](values) for case, values in runs]


def tasks_of(setup: Setup, backend: str) -> dict[str, CaseTask]:
    """Each case's :class:`CaseTask`."""
    return {label: CaseTask(system, tuple(t.output for t in setup.targets if t.case == label), backend)
            for label, system in setup.systems.items()}


@dataclass
class Evaluation:
    """The residuals at one point: its values, cost, each target's NRMSE, and the runs' errors."""

    values: dict
    cost: float
    nrmse: dict
    errors: dict
    curves: dict = field(default_factory=dict, repr=False)
    residuals: np.ndarray | None = field(default=None, repr=False)


@dataclass
class Fit:
    """What :func:`fit` found: the fitted values, their standard errors and correlations at the
    last complete iterate, the final evaluation, every evaluation's figures, and how it ended."""

    setup: Setup
    values: dict
    errors: dict
    correlation: np.ndarray
    final: Evaluation
    history: list[Evaluation]
    runs: int
    status: str
    message: str

    def at_bound(self, free: Free) -> bool:
        """Whether the fit left ``free`` at one of its bounds (its error then means little)."""
        return free.to_x(self.values[free.target]) <= DIFF or free.to_x(self.values[free.target]) >= 1 - DIFF

    @property
    def poor(self) -> list[str]:
        """Why the fit is poor: each output over the goal, each failed run; empty for a good fit."""
        goal = self.setup.calibration.goal
        out = [f"{case}: {output} NRMSE {100 * e:.3g} % > the goal {100 * goal:g} %"
               for (case, output), e in self.final.nrmse.items() if not e <= goal]
        return out + [f"{case}: the run failed: {error}" for case, error in self.final.errors.items()]


Progress = Callable[[str, Evaluation], None]
"""Told of each evaluation: ``("evaluation", ev)`` for a point the optimiser asked for,
``("iterate", ev)`` when the Jacobian at a new iterate is done."""


def fit(setup: Setup, batch: Batch, max_evaluations: int = 50, progress: Progress | None = None) -> Fit:
    """Fit the free values of ``setup`` (module docstring) by running its cases through ``batch``.

    Parameters
    ----------
    setup : Setup
        From :func:`resolve`.
    batch : Batch
        Runs the cases (:func:`local_batch`, or on Dask workers).
    max_evaluations : int, optional
        At most this many evaluations of every case (the Jacobians' runs not counted).
    progress : Progress, optional

    Returns
    -------
    Fit
        At the last complete iterate (a point with its Jacobian).

    Raises
    ------
    Interrupted
        With the fit at the last complete iterate as its ``fit`` attribute (None before the first).
    """
    from scipy.optimize import least_squares

    search = _Search(setup, batch, progress or (lambda kind, ev: None))
    x0 = np.array([f.to_x(f.start) for f in setup.free])
    try:
        found = least_squares(search.residuals, x0, jac=search.jacobian, bounds=(0.0, 1.0), method="trf",
                              x_scale=1.0, max_nfev=max_evaluations, ftol=1e-6, xtol=1e-6, gtol=1e-8)
    except Interrupted as e:
        e.fit = search.result("interrupted", f"interrupted after {len(search.history)} evaluations") \
            if search.last is not None else None
        raise
    status = "converged" if found.status > 0 else "stopped"
    return search.result(status, found.message)


class _Search:
    """The residuals and the Jacobian for ``least_squares``, with what they ran."""

    def __init__(self, setup: Setup, batch: Batch, progress: Progress):
        self.setup, self.batch, self.progress = setup, batch, progress
        self.free, self.n = setup.free, len(setup.parameters)
        self.history: list[Evaluation] = []
        self.runs = 0
        self.last = None  # (x, J, evaluation) at the last complete iterate
        self._cache: dict = {}

    def values(self, x) -> dict:
        return {f.target: f.from_x(v) for f, v in zip(self.free, x)}

    def parameters(self, x) -> dict:
        """The runs' changes at ``x``: each fitted value set to its parameter and those ``also`` names."""
        return {target: f.from_x(v) for f, v in zip(self.setup.parameters, x) for target in f.targets}

    def _run(self, points: list) -> list[dict]:
        """Each point's curves: {case: {output: (t, y)} or the error text}, every run in one batch."""
        cases = list(self.setup.systems)
        runs = [(case, self.parameters(x)) for x in points for case in cases]
        answers = self.batch(runs)
        self.runs += len(runs)
        return [dict(zip(cases, answers[k * len(cases):(k + 1) * len(cases)])) for k in range(len(points))]

    def evaluate(self, x) -> Evaluation:
        key = tuple(np.asarray(x, dtype=float))
        if key not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = self._evaluation(x, self._run([x])[0])
            self.history.append(dataclasses.replace(self._cache[key], curves={}, residuals=None))  # its figures
            self.progress("evaluation", self._cache[key])
        return self._cache[key]

    def _evaluation(self, x, curves: dict) -> Evaluation:
        parts = residuals(self.setup, curves, self.values(x).get("delay", 0.0))
        r = np.concatenate(parts)
        # each target's part is w (y - m)/(range sqrt(N)): its norm over w is the NRMSE
        nrmse = {(t.case, t.output): math.inf if isinstance(curves[t.case], str) else
                 float(np.linalg.norm(p)) / t.weight for t, p in zip(self.setup.targets, parts)}
        errors = {case: answer for case, answer in curves.items() if isinstance(answer, str)}
        return Evaluation(self.values(x), 0.5 * float(r @ r), nrmse, errors, curves, r)

    def residuals(self, x) -> np.ndarray:
        return self.evaluate(x).residuals

    def jacobian(self, x) -> np.ndarray:
        ev = self.evaluate(x)
        r0 = ev.residuals
        steps = [DIFF if x[j] + DIFF <= 1.0 else -DIFF for j in range(len(x))]
        points = [np.where(np.arange(len(x)) == j, x[j] + steps[j], x) for j in range(self.n)]
        columns = []
        for j, curves in enumerate(self._run(points) if points else []):
            delay = self.values(points[j]).get("delay", 0.0)
            columns.append((np.concatenate(residuals(self.setup, curves, delay)) - r0) / steps[j])
        if len(x) > self.n:  # the delay: the same curves, shifted
            shifted = self.values(np.where(np.arange(len(x)) == self.n, x[self.n] + steps[self.n], x))["delay"]
            columns.append((np.concatenate(residuals(self.setup, ev.curves, shifted)) - r0) / steps[self.n])
        jac = np.column_stack(columns)
        self.last = (np.array(x, dtype=float), jac, ev)
        self.progress("iterate", ev)
        return jac

    def result(self, status: str, message: str) -> Fit:
        x, jac, ev = self.last
        errors, correlation = standard_errors(self.free, x, jac, ev.cost)
        return Fit(self.setup, ev.values, errors, correlation, ev, self.history, self.runs, status, message)


def residuals(setup: Setup, curves: dict, delay: float) -> list[np.ndarray]:
    """Each target's residuals (module docstring) from the cases' curves, with the delay."""
    parts = []
    for t in setup.targets:
        answer, k = curves[t.case], t.weight / (t.scale * math.sqrt(len(t.time)))
        if isinstance(answer, str):
            parts.append(np.full(len(t.time), FAILED_RESIDUAL * t.weight / math.sqrt(len(t.time))))
        else:
            time, y = answer[t.output]
            parts.append(k * (np.interp(t.time - delay, time, y) - t.measured))
    return parts


def standard_errors(free: tuple[Free, ...], x: np.ndarray, jac: np.ndarray, cost: float):
    """Each value's standard error in its unit and the correlation matrix (module docstring);
    ``inf`` and NaN for a value the records do not determine."""
    m, n = jac.shape
    variance = 2.0 * cost / max(m - n, 1)
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    determined = s > 1e-8 * s[0] if s.size and s[0] > 0 else np.zeros(n, bool)
    vt_d = vt[determined] / s[determined][:, None]
    cov = variance * vt_d.T @ vt_d
    undetermined = np.any(np.abs(vt[~determined]) > 0.1, axis=0) if (~determined).any() else np.zeros(n, bool)
    se_x = np.where(undetermined, np.inf, np.sqrt(np.maximum(np.diag(cov), 0.0)))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(se_x, se_x)
    correlation[undetermined, :] = np.nan
    correlation[:, undetermined] = np.nan
    values = [f.from_x(v) for f, v in zip(free, x)]
    errors = {f.target: abs(f.slope(v)) * e for f, v, e in zip(free, values, se_x)}
    return errors, correlation
