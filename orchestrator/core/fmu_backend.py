"""Running component instances as FMUs through FMPy.

The master talks to an instance through a small interface (``set_parameters``, ``calculated``,
``initialize``, ``handles``, ``get``, ``set``, ``do_step``, ``close``), which
:mod:`orchestrator.core.inprocess` implements as well. Here each call is one FMI call; the per-step
ones (``get``, ``set``, ``do_step``) go straight to FMPy's ctypes functions with buffers made
once, because the master makes about fifteen of them per step.

For rollback, an FMU instance also gets, sets, frees, serialises and deserialises its FMU state
(``get_state``, ``set_state``, ``free_state``, ``serialize_state``, ``deserialize_state``).

Each instance logs into its own list (FMI logging on, every category), which failures quote.
"""

from __future__ import annotations

import atexit
import ctypes
import json
import re
import shutil
import zipfile
from pathlib import Path
from typing import Any

from .catalog import model_description
from .errors import InitializationFailed, SimulationError
from .fmu_state import FmuStateCalls
from .output import temporary_folder
from .system import Instance

_TRUE = ctypes.c_int(1)
OWN_BINARY_MARK = "resources/servo-line-python.txt"
"""An FMU whose binary is this project's (build_fmus.PYTHON_CONFIG); without it, pythonfmu's."""
OWN_PACKAGE_MARK = "resources/servo-line-slave.txt"  # its Linux binary imports its build's package, named there
NOT_UNZIPPED = re.compile(r"documentation/|binaries/(?!linux64/)|resources/(?!servo)")
"""What that binary does not read on Linux (in the resources: the Python laid out for pythonfmu's)."""
LOG_LINES_KEPT = 200
WARNINGS_KEPT = 50
STATUS = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"]

# FMPy's C logger proxy (which formats the printf-style messages) keeps one Python logger for
# the whole process, so there is one logger, and each instance's callbacks carry a key in
# componentEnvironment that says whose log a message belongs to.
_LOGS: dict[int, list[str]] = {}
_WARNINGS: dict[int, list[str]] = {}
_REJECTIONS: dict[int, list[dict]] = {}
REJECTION = "servoLineRejection"
"""The log category in which our FMUs send a rejected parameter as JSON
(``fmus._component.REJECTION``; the orchestrator knows the FMUs only by what they send)."""
_next_key = iter(range(1, 1 << 62))
_logger_function = None


def _log_message(environment, instance_name, status, category, message):
    log = _LOGS.get(environment or 0)
    if log is None:
        return
    text = message.decode("utf-8", "replace") if message else ""
    if category == REJECTION.encode():
        _rejected(environment or 0, text)
        return
    log.append(f"[{STATUS[status] if 0 <= status < len(STATUS) else status}] {text}")
    del log[:-LOG_LINES_KEPT]
    warnings = _WARNINGS.get(environment or 0)
    if status == 1 and warnings is not None and len(warnings) < WARNINGS_KEPT:
        warnings.append(text)


def _rejected(key: int, text: str) -> None:
    """Keep a rejected parameter that an FMU sent as data (its human line is logged as well)."""
    try:
        rejection = json.loads(text)
    except ValueError:
        return
    found = _REJECTIONS.get(key)
    if found is not None and isinstance(rejection, dict) and isinstance(rejection.get("message"), str):
        found.append(rejection)


def _callbacks(key: int):
    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    global _logger_function
    if _logger_function is None:
        _logger_function = fmi2CallbackLoggerTYPE(_log_message)
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _logger_function
    callbacks.allocateMemory = defaultCallbacks.allocateMemory
    callbacks.freeMemory = defaultCallbacks.freeMemory
    callbacks.componentEnvironment = key
    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks


# Each FMU is unzipped once per process and its folder kept until the process ends: a run that
# unzipped afresh would load a new copy of the FMU's shared library (and its Python slave)
# every time, and a process that runs many (tune, compare) slowed down with every run and,
# once in several hundred runs, failed with a corrupted heap (SIGABRT).
_UNZIPPED: dict[tuple[str, int, int], tuple[Any, Path]] = {}
_UNZIP_ROOT: list[Path] = []


def _unzipped(fmu: Path) -> tuple[Any, Path]:
    from fmpy import extract

    stat = fmu.stat()
    key = (str(fmu.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _UNZIPPED:
        if not _UNZIP_ROOT:
            _UNZIP_ROOT.append(temporary_folder("fmus"))
            atexit.register(shutil.rmtree, _UNZIP_ROOT[0], True)
        folder = extract(str(fmu), unzipdir=str(_UNZIP_ROOT[0] / f"{fmu.stem}-{len(_UNZIPPED)}"),
                         include=_unzip_filter(fmu))
        _UNZIPPED[key] = (model_description(fmu), Path(folder))
    return _UNZIPPED[key]


def _unzip_filter(fmu: Path):
    """None (all of ``fmu``), or for an FMU of :data:`OWN_PACKAGE_MARK` on Linux all but
    :data:`NOT_UNZIPPED`, its build's package only with the first FMU of the build (they share it)."""
    from fmpy import platform

    with zipfile.ZipFile(fmu) as archive:
        if platform != "linux64" or OWN_PACKAGE_MARK not in archive.namelist():
            return None
        package = archive.read(OWN_PACKAGE_MARK).decode("utf-8", "replace").strip().split(".")[0]
    shared = package.isidentifier() and any(_UNZIP_ROOT[0].glob(f"*/resources/{package}/"))
    return lambda name: not (NOT_UNZIPPED.match(name) or shared and name.startswith(f"resources/{package}/"))


def _per_step_functions(fmu):
    """fmi2GetReal, fmi2SetReal and fmi2DoStep of the FMU's library, for the master's traffic:
    called with the GIL held (``ctypes.PyDLL``: FMPy's ``CDLL`` releases it, and a Python FMU
    takes it straight back, a handoff per call that costs about as much as the call) and with
    arguments that are ctypes objects already (no ``argtypes`` to convert them by)."""
    library = ctypes.PyDLL(fmu.dll._name)  # the library FMPy loaded, by its path: the same handle
    found = []
    for name in ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep"):
        function = getattr(library, name)
        function.restype = ctypes.c_int
        found.append(function)
    return found


class FmuBackend:
    """Creates :class:`FmuInstance` objects from FMUs unzipped once per process."""

    name = "fmu"

    def instantiate(self, instance: Instance) -> "FmuInstance":
        """An FMU instance of ``instance``'s component type, its FMU unzipped on first use.

        Parameters
        ----------
        instance : Instance
            The system's instance; its type names the ``.fmu`` file.

        Returns
        -------
        FmuInstance

        Raises
        ------
        SimulationError
            If the FMU cannot be instantiated (``fmi2Instantiate`` fails), with its log.
        """
        md, folder = _unzipped(instance.type.fmu)
        return FmuInstance(instance, md, folder)

    def close(self) -> None:
        """Nothing to do: the unzipped FMUs stay for the next run of this process."""


class FmuInstance(FmuStateCalls):
    """One FMU instance (FMI 2.0 co-simulation) driven through FMPy.

    Parameters
    ----------
    instance : Instance
        The system's instance; its name is the FMU's instance name.
    md : fmpy.model_description.ModelDescription
        The FMU's model description, which maps variable names to value references.
    folder : Path
        Where the FMU is unzipped.

    Attributes
    ----------
    name : str
        The instance's name in the scenario.
    log : list of str
        The FMU's log, ``[STATUS] message``, the last :data:`LOG_LINES_KEPT` lines.

    Raises
    ------
    SimulationError
        If ``fmi2Instantiate`` fails.
    """

    def __init__(self, instance: Instance, md, folder: Path):
        from fmpy.fmi2 import FMU2Slave

        self.name = instance.name
        self.log: list[str] = []
        self._warnings: list[str] = []
        self._rejections: list[dict] = []
        self._variables = {v.name: v for v in md.modelVariables}
        self._choices = {name: v.items for name, v in instance.type.variables.items() if v.items}
        self._key = next(_next_key)
        _LOGS[self._key] = self.log
        _WARNINGS[self._key] = self._warnings
        _REJECTIONS[self._key] = self._rejections
        self._callbacks = _callbacks(self._key)  # kept: the FMU holds a pointer to it
        self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(folder),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance.name)
        try:
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as e:
            raise SimulationError(self.name, None, f"cannot instantiate {instance.type.fmu.name}: {e}",
                                  self.log) from None
        self._component = ctypes.c_void_p(self._fmu.component)
        self._stock_binary = not (folder / OWN_BINARY_MARK).exists()
        self._get_real, self._set_real, self._do_step = _per_step_functions(self._fmu)
        self._instantiated = True
        self._in_init = False

    # --- set-up ---------------------------------------------------------------------------
    def set_parameters(self, values: dict[str, Any]) -> None:
        """``fmi2Set<Type>`` of each parameter, as the variable's type (Real, Integer, Boolean, String) takes it,
        a choice's name as its number (``fmi2SetInteger``).

        Parameters
        ----------
        values : dict[str, Any]
            Variable name -> value, SI.
        """
        for name, value in values.items():
            v = self._variables[name]
            vr = [v.valueReference]
            if v.type == "Real":
                self._fmu.setReal(vr, [float(value)])
            elif name in self._choices:  # a choice: the scenario's name, as the FMU numbers it
                self._fmu.setInteger(vr, [self._choices[name][value]])
            elif v.type == "Integer":
                self._fmu.setInteger(vr, [int(value)])
            elif v.type == "Boolean":
                self._fmu.setBoolean(vr, [bool(value)])
            elif v.type == "String":
                self._fmu.setString(vr, [str(value)])

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        """``fmi2SetupExperiment`` from ``start_time`` to ``stop_time`` [s], then ``fmi2EnterInitializationMode``."""
        self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self._fmu.enterInitializationMode()
        self._in_init = True

    def calculated(self, name: str) -> float:
        """``fmi2GetReal`` of the calculated parameter ``name``, SI."""
        return self._fmu.getReal([self._variables[name].valueReference])[0]

    def initialize(self) -> None:
        """Leave initialisation mode (``fmi2ExitInitializationMode``).

        Raises
        ------
        InitializationFailed
            If the FMU refuses, with its reasons: the rejections it sent as data
            (:data:`REJECTION`), located by parameter; else its ``[ERROR]`` log lines, unlocated.
        """
        from fmpy.fmi1 import FMICallException

        start, rejected = len(self.log), len(self._rejections)
        try:
            self._fmu.exitInitializationMode()
        except FMICallException as e:
            problems = [(r.get("parameter") or None, r["message"]) for r in self._rejections[rejected:]]
            if not problems:  # an FMU that does not send its reasons as data: what it logged, unlocated
                lines = [line.split("] ", 1)[-1] for line in self.log[start:] if line.startswith("[ERROR]")]
                problems = [(None, "; ".join(lines) or "the FMU refused to initialise (no reason logged)")]
            self._failed(e.status)
            raise InitializationFailed(problems) from None
        self._in_init = False

    # --- per step ---------------------------------------------------------------------------
    def handles(self, names: list[str]):
        """The value references of ``names`` and a buffer for their values, as ctypes objects.

        Returns
        -------
        tuple
            ``(value references, count, buffer)``, made once: the per-step calls convert nothing.
        """
        n = len(names)
        vrs = (ctypes.c_uint * n)(*(self._variables[name].valueReference for name in names))
        return vrs, ctypes.c_size_t(n), (ctypes.c_double * n)()

    def get(self, handles) -> list[float]:
        """``fmi2GetReal`` of the variables of ``handles`` (from :meth:`handles`); their values, SI.

        Raises
        ------
        SimulationError
            If the FMU returns ``fmi2Error`` or worse, with its log.
        """
        vrs, n, buffer = handles
        status = self._get_real(self._component, vrs, n, buffer)
        if status > 1:
            self._failed(status)
            raise SimulationError(self.name, None, "fmi2GetReal failed", self.log)
        return buffer[:]

    def set(self, handles, values) -> None:
        """``fmi2SetReal`` of the variables of ``handles`` (from :meth:`handles`) to ``values``, SI.

        Raises
        ------
        SimulationError
            If the FMU returns ``fmi2Error`` or worse, with its log.
        """
        vrs, n, buffer = handles
        buffer[:] = values
        status = self._set_real(self._component, vrs, n, buffer)
        if status > 1:
            self._failed(status)
            raise SimulationError(self.name, None, "fmi2SetReal failed", self.log)

    def _failed(self, status: int) -> None:
        """With pythonfmu's stock binary (the fallback without a C compiler), an instance that
        returned fmi2Fatal must not be called again, not even freed: pythonfmu 0.7.0 has released
        the slave's Python objects already, and fmi2FreeInstance would release them a second
        time (a double decrement that corrupts the interpreter's heap). The project's binary
        frees an instance safely after any status."""
        if status >= STATUS.index("FATAL") and self._stock_binary:
            self._instantiated = False

    def do_step(self, t: float, h: float) -> None:
        """``fmi2DoStep`` from ``t`` by ``h`` [s], with ``noSetFMUStatePriorToCurrentPoint`` true.

        Raises
        ------
        SimulationError
            If the FMU returns ``fmi2Error`` or worse: at time ``t``, with the last error it logged
            (or the status) and the last ten lines of its log.
        """
        status = self._do_step(self._component, ctypes.c_double(t), ctypes.c_double(h), _TRUE)
        if status > 1:
            self.step_failed(status, t)

    def fmi_calls(self) -> tuple[int, int, int, int]:
        """The addresses of this FMU's ``fmi2GetReal``, ``fmi2SetReal``, ``fmi2DoStep`` and of the
        instance, for the master's compiled loop (:mod:`orchestrator.core.fmi_stepping`)."""
        functions = (self._get_real, self._set_real, self._do_step)
        return (*(ctypes.cast(f, ctypes.c_void_p).value for f in functions), self._component.value)

    def call_failed(self, call: str, status: int) -> None:
        """Raise the error of a ``call`` (``fmi2GetReal``, ``fmi2SetReal``) that returned ``status``
        (worse than fmi2Warning), as :meth:`get` and :meth:`set` do."""
        self._failed(status)
        raise SimulationError(self.name, None, f"{call} failed", self.log)

    def step_failed(self, status: int, t: float) -> None:
        """Raise the error of an ``fmi2DoStep`` at ``t`` that returned ``status`` (worse than
        fmi2Warning): the last error the FMU logged (or the status) and the last ten lines of its log."""
        if status > 1:
            self._failed(status)
            errors = [line.split("] ", 1)[-1] for line in self.log if line.startswith(("[ERROR]", "[FATAL]"))]
            message = errors[-1] if errors else f"fmi2DoStep returned {STATUS[status]}"
            prefix = f"{self.name} at t = "
            if message.startswith(prefix):
                message = message.split(": ", 1)[-1]
            raise SimulationError(self.name, t, message, self.log[-10:])

    @property
    def warnings(self) -> list[str]:
        """The FMU's warnings (logged at warning level), without its instance-name prefix."""
        prefix = f"{self.name}: "
        return [w[len(prefix):] if w.startswith(prefix) else w for w in self._warnings]

    def close(self) -> None:
        """Terminate and free the instance, safe after any failure (a fatal stock binary is left alone)."""
        _LOGS.pop(self._key, None)
        _WARNINGS.pop(self._key, None)
        _REJECTIONS.pop(self._key, None)
        if self._instantiated:
            try:
                if not self._in_init:
                    self._fmu.terminate()
            except Exception:  # noqa: BLE001 - terminating a failed instance may fail; free it anyway
                pass
            self._fmu.freeInstance()
            self._instantiated = False
