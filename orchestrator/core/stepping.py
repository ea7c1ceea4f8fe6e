"""The master's loop compiled: many communication points per call, without Python.

When every instance has a compiled kernel (:meth:`models.interface.Model.kernel`), the exchange
plan (:mod:`orchestrator.core.exchange`) becomes flat arrays of addresses, and :func:`run_block`
carries it out for a block of communication points exactly as the Python loop of
:func:`orchestrator.core.master.run` does, in the same order: per stage the feed-through outputs
brought up to date, every read, every write, the recorded values; the final reads; then every
instance steps. The rows go into a block the master hands to the recorder.

It returns to the master at the end of the block (for progress, interrupts and the recorder),
and as soon as a kernel returns anything but ``KERNEL_DONE``: the master then calls that
model's ``_after_kernel`` (which raises, notes a warning or takes the step in Python) and resumes
the block with the next instance's step.

Uncompiled (no compiler at install), :data:`COMPILED` is false and the master keeps its Python
loop; so does a system with an instance that has no kernel (the FMU backend).
"""

from __future__ import annotations

import json
import os
import warnings

import cython
import numpy as np
from cython.parallel import prange

from models._compiled import source_hash

if not cython.compiled:  # compiled: the kernels' pointer types (stepping.pxd); uncompiled the loop never runs
    StepFunction = RefreshFunction = None

MANIFEST = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_compiled.json")
"""``setup.py`` lists this module's source hash here when it compiles it."""


def compiled_from_source(name: str) -> bool:
    """Whether the module ``name`` of this package runs compiled from its source as it is now (a
    changed source: the master keeps its Python loop until the next install, and says so)."""
    module = __import__(f"{__package__}.{name}", fromlist=["x"]) if name != "stepping" else None
    if not (cython.compiled if module is None else getattr(module, "__file__", "").endswith(".so")):
        return False
    try:
        with open(MANIFEST) as f:
            compiled_from = json.load(f).get(name)
    except (OSError, ValueError):
        compiled_from = None
    if compiled_from == source_hash(os.path.join(os.path.dirname(MANIFEST), f"{name}.py")):
        return True
    warnings.warn(f"orchestrator.core.{name} changed since compiled: the master's Python loop runs (slower); "
                  "`pip install -e .` compiles it again", stacklevel=2)
    return False


COMPILED = compiled_from_source("stepping")
"""Whether the compiled loop runs (only then can :func:`run_block` follow addresses)."""


THREADS_VARIABLE = "SERVO_LINE_THREADS"
"""Set to a number: the instances step on that many threads; unset (or 1), serially. The results
are the same bit for bit. Worth it only for a system whose step takes tens of microseconds (a
few thousand MOC sections), and only with the cores free: the threads meet at every step, and
where another process holds the second core each meeting waits for the scheduler (a millisecond),
so it is not on by default (a sweep's workers take the cores already)."""


def threads() -> int:
    """The threads the instances step on: ``$SERVO_LINE_THREADS`` if it is a whole number > 0, else 1."""
    given = os.environ.get(THREADS_VARIABLE, "").strip()
    return int(given) if given.isdigit() and int(given) > 0 else 1


def compiled_plan(stages, final_reads, instances) -> Plan | None:
    """The exchange plan as a :class:`Plan`, or ``None`` where the Python loop must run it.

    Parameters
    ----------
    stages : list of Stage
        The exchange plan's stages (:func:`orchestrator.core.exchange.exchange_plan`).
    final_reads : list of FinalRead
    instances : list
        Every instance, in stepping order.

    Returns
    -------
    Plan or None
        ``None`` if this module is not compiled, or an instance has no compiled kernel.
    """
    if not COMPILED:
        return None
    kernels = [getattr(i, "kernel", lambda: None)() for i in instances]
    if any(k is None for k in kernels):
        return None
    index = {id(i): n for n, i in enumerate(instances)}
    variables = {id(i): k[3] for i, k in zip(instances, kernels)}
    rows, base = [], 0  # the values of every stage's reads, one after the other
    for reads, writes, recorded in stages:
        offsets, addresses = [], []
        for instance, handles in reads:
            offsets.append(base + len(addresses))
            addresses += [variables[id(instance)][a] for a in handles]
        base += len(addresses)
        written = [(variables[id(instance)][a], offsets[ra] + rb)
                   for instance, handles, picks in writes for a, (ra, rb) in zip(handles, picks)]
        columns = [(column, offsets[ra] + rb) for column, ra, rb in recorded]
        rows.append(([index[id(i)] for i, _ in reads], addresses, written, columns))
    final = ([index[id(i)] for i, _, _ in final_reads], None,
             [(column, variables[id(i)][handles[b]]) for i, handles, recorded in final_reads for column, b in recorded])
    return Plan(rows, final, [k[:3] for k in kernels])


class Plan:
    """The exchange plan as flat arrays of addresses (module docstring).

    Parameters
    ----------
    stages : list of tuple
        Per stage ``(refresh, reads, writes, recorded)``: the instance indices whose feed-through
        outputs to refresh, the addresses read into the stage's values, ``(address, value)``
        written, ``(column, value)`` recorded.
    final : tuple
        ``(refresh, reads, recorded)`` of the final reads: ``(column, address)`` each.
    kernels : list of tuple
        Per instance, in stepping order, ``(step, refresh, model)`` (:meth:`Model.kernel`).
    """

    def __init__(self, stages, final, kernels):
        def flat(rows, width):
            return np.array(rows, dtype=np.intp).reshape(-1, width)

        self.stage_ends = np.cumsum([[len(r), len(a), len(w), len(c)] for r, a, w, c in stages],
                                    axis=0).astype(np.intp).reshape(-1, 4)
        self.refresh = flat([i for r, _, _, _ in stages for i in r], 1)[:, 0].copy()
        self.reads = flat([a for _, a, _, _ in stages for a in a], 1)[:, 0].copy()
        self.writes = flat([w for _, _, ws, _ in stages for w in ws], 2)
        self.recorded = flat([c for _, _, _, cs in stages for c in cs], 2)
        self.final_refresh = np.array(final[0], dtype=np.intp)
        self.final_reads = flat(list(final[2]), 2)
        self.kernels = flat(kernels, 3)
        self.values = np.zeros(max(1, len(self.reads)))
        self.codes = np.zeros(len(self.kernels), dtype=np.intc)
        """After a parallel step (``threads > 1``), each instance's kernel code."""
        self.threads = threads()
        """The threads the instances step on (:func:`threads`); results are the same on any."""


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _double(address: cython.Py_ssize_t) -> cython.p_double:
    return cython.cast(cython.p_double, address)


def run_block(plan: Plan, rows: np.ndarray, t0: float, h: float, first: int, last: int, n_steps: int,
              every: int, resume: int) -> tuple[int, int, int, int]:
    """Carry out the communication points ``first`` to ``last`` (module docstring).

    Parameters
    ----------
    plan : Plan
    rows : numpy.ndarray
        ``(rows, columns)``, where the recorded rows go from its first row on.
    t0, h : float
        [s] the start time and the step; point ``n`` is at ``t0 + n h``.
    first, last : int
        The points of the block; at ``n_steps`` (the last point) nothing steps.
    n_steps : int
        The run's steps.
    every : int
        Record every this many points (and the last).
    resume : int
        ``0``: start with point ``first``'s exchange; ``k > 0``: its exchange is done, start its
        stepping with instance ``k``.

    Returns
    -------
    point, instance, code, filled : int
        Where it stopped: the point and the instance whose kernel returned ``code`` (``code`` 0:
        the block is done, ``point`` the next one), and the rows filled. On several threads
        every instance has stepped, and ``code`` -1 says to look at ``plan.codes``.
    """
    return _run(plan, rows, t0, h, first, last, n_steps, every, resume)


@cython.cfunc
def _run(plan: Plan, rows: cython.double[:, ::1], t0: cython.double, h: cython.double, first: cython.Py_ssize_t,
         last: cython.Py_ssize_t, n_steps: cython.Py_ssize_t, every: cython.Py_ssize_t,
         resume: cython.Py_ssize_t) -> tuple:
    ends: cython.Py_ssize_t[:, ::1] = plan.stage_ends
    refresh: cython.Py_ssize_t[::1] = plan.refresh
    reads: cython.Py_ssize_t[::1] = plan.reads
    writes: cython.Py_ssize_t[:, ::1] = plan.writes
    recorded: cython.Py_ssize_t[:, ::1] = plan.recorded
    final_refresh: cython.Py_ssize_t[::1] = plan.final_refresh
    final_reads: cython.Py_ssize_t[:, ::1] = plan.final_reads
    kernels: cython.Py_ssize_t[:, ::1] = plan.kernels
    values: cython.double[::1] = plan.values
    codes: cython.int[::1] = plan.codes
    threads: cython.int = plan.threads
    filled: cython.Py_ssize_t = 0
    point: cython.Py_ssize_t = last + 1
    stopped: cython.Py_ssize_t = 0
    code: cython.int = 0
    n: cython.Py_ssize_t
    i: cython.Py_ssize_t
    with cython.nogil:
        for n in range(first, last + 1):
            t: cython.double = t0 + n * h
            start: cython.Py_ssize_t = resume
            resume = 0
            if start == 0:
                keep: cython.bint = n % every == 0 or n == n_steps
                _exchange(ends, refresh, reads, writes, recorded, values, kernels, rows, filled, keep)
                if keep:
                    _final(final_refresh, final_reads, kernels, rows, filled, t)
                    filled += 1
                if n == n_steps:
                    point = n + 1
                    break
            if threads > 1 and start == 0:  # Jacobi: every instance from the values set, in any order
                for i in prange(kernels.shape[0], num_threads=threads, schedule="static"):
                    codes[i] = _step(kernels[i, 0], kernels[i, 2], t, h)
                for i in range(kernels.shape[0]):
                    if codes[i] != 0:
                        point, code = n, -1
                if code != 0:
                    break
                continue
            for i in range(start, kernels.shape[0]):
                code = _step(kernels[i, 0], kernels[i, 2], t, h)
                if code != 0:
                    point, stopped = n, i
                    break
            if code != 0:
                break
    return (point, stopped, code, filled)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _exchange(ends: cython.Py_ssize_t[:, ::1], refresh: cython.Py_ssize_t[::1], reads: cython.Py_ssize_t[::1],
              writes: cython.Py_ssize_t[:, ::1], recorded: cython.Py_ssize_t[:, ::1], values: cython.double[::1],
              kernels: cython.Py_ssize_t[:, ::1], rows: cython.double[:, ::1], row: cython.Py_ssize_t,
              keep: cython.bint) -> cython.void:
    """Every stage of one communication point: refresh, reads, writes, recorded columns."""
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    r0: cython.Py_ssize_t = 0
    a0: cython.Py_ssize_t = 0
    w0: cython.Py_ssize_t = 0
    c0: cython.Py_ssize_t = 0
    for k in range(ends.shape[0]):
        for j in range(r0, ends[k, 0]):
            _refresh(kernels[refresh[j], 1], kernels[refresh[j], 2])
        for j in range(a0, ends[k, 1]):
            values[j] = _double(reads[j])[0]
        for j in range(w0, ends[k, 2]):
            _double(writes[j, 0])[0] = values[writes[j, 1]]
        if keep:
            for j in range(c0, ends[k, 3]):
                rows[row, recorded[j, 0]] = values[recorded[j, 1]]
        r0, a0, w0, c0 = ends[k, 0], ends[k, 1], ends[k, 2], ends[k, 3]


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _final(final_refresh: cython.Py_ssize_t[::1], final_reads: cython.Py_ssize_t[:, ::1],
           kernels: cython.Py_ssize_t[:, ::1], rows: cython.double[:, ::1], row: cython.Py_ssize_t,
           t: cython.double) -> cython.void:
    """The final reads of a recorded point, and its time."""
    j: cython.Py_ssize_t
    for j in range(final_refresh.shape[0]):
        _refresh(kernels[final_refresh[j], 1], kernels[final_refresh[j], 2])
    for j in range(final_reads.shape[0]):
        rows[row, final_reads[j, 0]] = _double(final_reads[j, 1])[0]
    rows[row, 0] = t


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _step(function: cython.Py_ssize_t, model: cython.Py_ssize_t, t: cython.double, h: cython.double) -> cython.int:
    return cython.cast(StepFunction, cython.cast(cython.p_void, function))(cython.cast(cython.p_void, model), t, h)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _refresh(function: cython.Py_ssize_t, model: cython.Py_ssize_t) -> cython.void:
    cython.cast(RefreshFunction, cython.cast(cython.p_void, function))(cython.cast(cython.p_void, model))


def kernel_loop(kernel, inputs: dict[str, float], outputs: list[str], n: int, h: float) -> float:
    """Step one model's kernel ``n`` times from C, as a host would (its inputs written, the step,
    its outputs read, each step), and return the wall time [s]; for the benchmark's reference of a
    host's cost (compiled only).

    Parameters
    ----------
    kernel : tuple
        :meth:`models.interface.Model.kernel` of the model.
    inputs : dict of str to float
        Model attribute -> the value written before each step.
    outputs : list of str
        Model attributes read after each step.
    n : int
        Steps.
    h : float
        [s] the step.
    """
    import time

    step, refresh, model, variables = kernel
    written = np.array([variables[a] for a in inputs], dtype=np.intp)
    values = np.array(list(inputs.values()), dtype=float)
    read = np.array([variables[a] for a in outputs], dtype=np.intp)
    started = time.perf_counter()
    _kernel_loop(step, refresh, model, written, values, read, n, h)
    return time.perf_counter() - started


@cython.cfunc
def _kernel_loop(step: cython.Py_ssize_t, refresh: cython.Py_ssize_t, model: cython.Py_ssize_t,
                 written: cython.Py_ssize_t[::1], values: cython.double[::1], read: cython.Py_ssize_t[::1],
                 n: cython.Py_ssize_t, h: cython.double) -> cython.double:
    total: cython.double = 0.0
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    with cython.nogil:
        for k in range(n):
            for j in range(written.shape[0]):
                _double(written[j])[0] = values[j]
            _step(step, model, k * h, h)
            _refresh(refresh, model)
            for j in range(read.shape[0]):
                total += _double(read[j])[0]
    return total
