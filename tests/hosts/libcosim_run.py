"""Run an SSP package in libcosim (libcosimpy) and save variables' time series, for tests/test_ssp.py.

    python libcosim_run.py PACKAGE.ssp STOP_TIME OUT.npz INSTANCE.VARIABLE [...]

Runs in its own process: libcosim ends the process (std::terminate) when an FMU fails, and
its worker threads step the FMUs, which here are Python (pythonfmu) in this interpreter.
``OUT.npz`` holds ``time`` [s] (libcosim's integer nanoseconds) and one array per variable,
from the start (after initialisation) to the last step.
"""

import sys

import numpy as np
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver


def main(package: str, stop_time: float, out: str, refs: list[str]) -> int:
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(package)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    stop_ns = int(round(stop_time * 1e9))
    observer = CosimObserver.create_time_series(buffer_size=stop_ns // 1000 + 10)
    execution.add_observer(observer)
    watched = []
    for ref in refs:
        instance, _, variable = ref.partition(".")
        references = {v.name.decode(): v.reference for v in execution.slave_variables(index[instance])}
        watched.append((ref, index[instance], references[variable]))
        observer.start_time_series(index[instance], references[variable], CosimVariableType.REAL)
    if not execution.simulate_until(stop_ns):
        print(f"libcosim stopped before {stop_time} s: {execution.status()}", file=sys.stderr)
        return 1
    arrays, times = {}, None
    for ref, slave, reference in watched:
        # libcosimpy 0.0.6 returns (time points [ns], step numbers, values), whatever its docstring says
        time_points, _, values = observer.time_series_real_samples(slave, reference, 0, stop_ns // 1000 + 10)
        arrays[ref] = np.asarray(values, dtype=float)
        times = np.asarray(time_points, dtype=np.int64)
    np.savez(out, time=times * 1e-9, time_ns=times, **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4:]))
