"""The master's loop compiled for FMUs: the exchange plan through the FMI functions, in blocks.

As :mod:`orchestrator.core.stepping` does for the models' kernels, for the FMU backend: each read
is one ``fmi2GetReal`` of the instance's value references into the stage's values, each write one
``fmi2SetReal`` of the values it picks, the recorded columns are copied, and every instance steps
with ``fmi2DoStep``, the functions called through their addresses without Python (an FMU whose
own step needs Python takes the GIL itself, as it must for any host). The calls and their order
are the Python loop's (:func:`orchestrator.core.master.run`); a status worse than fmi2Warning
returns to the master, which raises the error the instance's own call would have.
"""

from __future__ import annotations

import ctypes

import cython
import numpy as np

from .stepping import compiled_from_source

# Which call failed (run_block's `what`): GET, SET, STEP (compiled: the enum of fmi_stepping.pxd).
if not cython.compiled:  # compiled: the FMI functions' pointer types and the enum (fmi_stepping.pxd)
    GetReal = SetReal = DoStep = None
    GET, SET, STEP = 1, 2, 3

COMPILED = cython.compiled and compiled_from_source("fmi_stepping")
"""Whether the compiled loop runs (:func:`orchestrator.core.stepping.compiled_from_source`)."""


def _address(thing) -> int:
    return ctypes.cast(thing, ctypes.c_void_p).value or 0


class FmiPlan:
    """The exchange plan with each call's FMI function, component and value references.

    Parameters
    ----------
    stages : list of Stage
        The exchange plan's stages (:func:`orchestrator.core.exchange.exchange_plan`).
    final_reads : list of FinalRead
    instances : list
        Every instance, in stepping order; each with ``fmi_calls()``: the addresses of its
        ``fmi2GetReal``, ``fmi2SetReal``, ``fmi2DoStep`` and its component.
    """

    def __init__(self, stages, final_reads, instances):
        index = {id(i): n for n, i in enumerate(instances)}
        self.calls = np.array([i.fmi_calls() for i in instances], dtype=np.intp).reshape(-1, 4)
        reads, writes, picks, recorded, ends = [], [], [], [], []
        base = 0
        for stage_reads, stage_writes, stage_recorded in stages:
            offsets = []
            for instance, (vrs, n, _) in stage_reads:
                offsets.append(base)
                reads.append((index[id(instance)], _address(vrs), n.value, base))
                base += n.value
            for instance, (vrs, n, _), stage_picks in stage_writes:
                writes.append((index[id(instance)], _address(vrs), n.value, len(picks)))
                picks += [offsets[a] + b for a, b in stage_picks]
            recorded += [(column, offsets[a] + b) for column, a, b in stage_recorded]
            ends.append((len(reads), len(writes), len(recorded)))
        final = []
        for instance, (vrs, n, _), columns in final_reads:
            final.append((index[id(instance)], _address(vrs), n.value, base))
            recorded_final = [(column, base + b) for column, b in columns]
            recorded += recorded_final
            base += n.value
        self.ends = np.array(ends, dtype=np.intp).reshape(-1, 3)
        self.reads = np.array(reads + final, dtype=np.intp).reshape(-1, 4)
        self.stage_reads = len(reads)
        self.writes = np.array(writes, dtype=np.intp).reshape(-1, 4)
        self.picks = np.array(picks, dtype=np.intp)
        self.recorded = np.array(recorded, dtype=np.intp).reshape(-1, 2)
        self.stage_recorded = len(recorded) - sum(len(c) for _, _, c in final_reads)
        self.values = np.zeros(max(1, base))
        self.scratch = np.zeros(max([1] + [w[2] for w in writes]))


def run_block(plan: FmiPlan, rows: np.ndarray, t0: float, h: float, first: int, last: int, n_steps: int,
              every: int) -> tuple[int, int, int, int, int]:
    """Carry out the communication points ``first`` to ``last`` through the FMI functions.

    Returns
    -------
    point, instance, what, status, filled : int
        Where it stopped: the point, the instance whose call ``what`` (:data:`GET`, :data:`SET`,
        :data:`STEP`; 0: the block is done, ``point`` the next one) returned ``status``, and the
        rows filled.
    """
    return _run(plan, rows, t0, h, first, last, n_steps, every)


@cython.cfunc
def _run(plan: FmiPlan, rows: cython.double[:, ::1], t0: cython.double, h: cython.double,
         first: cython.Py_ssize_t, last: cython.Py_ssize_t, n_steps: cython.Py_ssize_t,
         every: cython.Py_ssize_t) -> tuple:
    calls: cython.Py_ssize_t[:, ::1] = plan.calls
    ends: cython.Py_ssize_t[:, ::1] = plan.ends
    reads: cython.Py_ssize_t[:, ::1] = plan.reads
    writes: cython.Py_ssize_t[:, ::1] = plan.writes
    picks: cython.Py_ssize_t[::1] = plan.picks
    recorded: cython.Py_ssize_t[:, ::1] = plan.recorded
    values: cython.double[::1] = plan.values
    scratch: cython.double[::1] = plan.scratch
    stage_reads: cython.Py_ssize_t = plan.stage_reads
    stage_recorded: cython.Py_ssize_t = plan.stage_recorded
    filled: cython.Py_ssize_t = 0
    point: cython.Py_ssize_t = last + 1
    failed: cython.Py_ssize_t = 0
    what: cython.int = 0
    status: cython.int = 0
    n: cython.Py_ssize_t
    i: cython.Py_ssize_t
    with cython.nogil:
        for n in range(first, last + 1):
            keep: cython.bint = n % every == 0 or n == n_steps
            what, failed, status = _exchange(calls, ends, reads, writes, picks, recorded, values, scratch, rows,
                                             filled, keep)
            if not what and keep:
                what, failed, status = _final(calls, reads, stage_reads, recorded, stage_recorded, values, rows,
                                              filled, t0 + n * h)
                filled += 0 if what else 1
            if what:
                point = n
                break
            if n == n_steps:
                point = n + 1
                break
            for i in range(calls.shape[0]):
                status = _step(calls[i, 2], calls[i, 3], t0 + n * h, h)
                if status > 1:
                    what, failed, point = STEP, i, n
                    break
            if what:
                break
    return (point, failed, what, status, filled)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _exchange(calls: cython.Py_ssize_t[:, ::1], ends: cython.Py_ssize_t[:, ::1], reads: cython.Py_ssize_t[:, ::1],
              writes: cython.Py_ssize_t[:, ::1], picks: cython.Py_ssize_t[::1], recorded: cython.Py_ssize_t[:, ::1],
              values: cython.double[::1], scratch: cython.double[::1], rows: cython.double[:, ::1],
              row: cython.Py_ssize_t, keep: cython.bint) -> tuple[cython.int, cython.Py_ssize_t, cython.int]:
    """Every stage of one point: its reads, its writes, its recorded values; ``(what, instance,
    status)`` of a call that failed, ``what`` 0 if none did."""
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    i: cython.Py_ssize_t
    status: cython.int
    r0: cython.Py_ssize_t = 0
    w0: cython.Py_ssize_t = 0
    c0: cython.Py_ssize_t = 0
    for k in range(ends.shape[0]):
        for j in range(r0, ends[k, 0]):
            status = _get(calls[reads[j, 0], 0], calls[reads[j, 0], 3], reads[j, 1], reads[j, 2],
                          cython.address(values[reads[j, 3]]))
            if status > 1:
                return GET, reads[j, 0], status
        for j in range(w0, ends[k, 1]):
            for i in range(writes[j, 2]):
                scratch[i] = values[picks[writes[j, 3] + i]]
            status = _set(calls[writes[j, 0], 1], calls[writes[j, 0], 3], writes[j, 1], writes[j, 2],
                          cython.address(scratch[0]))
            if status > 1:
                return SET, writes[j, 0], status
        if keep:
            for j in range(c0, ends[k, 2]):
                rows[row, recorded[j, 0]] = values[recorded[j, 1]]
        r0, w0, c0 = ends[k, 0], ends[k, 1], ends[k, 2]
    return 0, 0, 0


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _final(calls: cython.Py_ssize_t[:, ::1], reads: cython.Py_ssize_t[:, ::1], first_read: cython.Py_ssize_t,
           recorded: cython.Py_ssize_t[:, ::1], first_recorded: cython.Py_ssize_t, values: cython.double[::1],
           rows: cython.double[:, ::1], row: cython.Py_ssize_t,
           t: cython.double) -> tuple[cython.int, cython.Py_ssize_t, cython.int]:
    """The final reads of a recorded point, their columns and its time; as :func:`_exchange`."""
    j: cython.Py_ssize_t
    status: cython.int
    for j in range(first_read, reads.shape[0]):
        status = _get(calls[reads[j, 0], 0], calls[reads[j, 0], 3], reads[j, 1], reads[j, 2],
                      cython.address(values[reads[j, 3]]))
        if status > 1:
            return GET, reads[j, 0], status
    for j in range(first_recorded, recorded.shape[0]):
        rows[row, recorded[j, 0]] = values[recorded[j, 1]]
    rows[row, 0] = t
    return 0, 0, 0


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _get(function: cython.Py_ssize_t, component: cython.Py_ssize_t, vrs: cython.Py_ssize_t, n: cython.Py_ssize_t,
         values: cython.p_double) -> cython.int:
    return cython.cast(GetReal, cython.cast(cython.p_void, function))(
        cython.cast(cython.p_void, component), cython.cast(cython.p_uint, vrs), n, values)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _set(function: cython.Py_ssize_t, component: cython.Py_ssize_t, vrs: cython.Py_ssize_t, n: cython.Py_ssize_t,
         values: cython.p_double) -> cython.int:
    return cython.cast(SetReal, cython.cast(cython.p_void, function))(
        cython.cast(cython.p_void, component), cython.cast(cython.p_uint, vrs), n, values)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _step(function: cython.Py_ssize_t, component: cython.Py_ssize_t, t: cython.double,
          h: cython.double) -> cython.int:
    return cython.cast(DoStep, cython.cast(cython.p_void, function))(cython.cast(cython.p_void, component), t, h, 1)
