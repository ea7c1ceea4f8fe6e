"""The one shared base of the FMU slaves: FMI plumbing around a ``models`` component.

A slave module declares only which model it wraps::

    class Line(ComponentSlave):
        model_class = models.Line

and this base registers the FMI variables from the model's declarations (parameters from its
parameter dataclass, inputs, outputs and calculated parameters from its ``Var`` tables),
checks the parameters when initialisation ends, delegates ``do_step`` to ``model.step`` and
writes what pythonfmu leaves out of the model description: the unit of every real variable
(with ``UnitDefinitions``), ``ModelStructure/InitialUnknowns``, and output dependencies (which
tell any master that no output feeds through from an input except the declared ones).

Errors: pythonfmu turns a Python exception into ``fmi2Fatal``, and a ``do_step`` that returns
``False`` into ``fmi2Discard``. A non-physical parameter is logged at error level (naming the
parameter, its value and the rule) and then raised, so ``fmi2ExitInitializationMode`` fails
before any step; a step the model refuses (wrong step size, non-finite input) is logged at error
level and ``do_step`` returns ``False``.

Data for hosts that read it (the orchestrator does), besides what people read:

- a rejected parameter is also logged in the category :data:`REJECTION` (declared in the model
  description's ``LogCategories``) as JSON: ``{"parameter", "value", "unit", "rule", "message"}``;
- a variable whose unit is a template in terms of the signal unit ``M`` (a controller's ``Kp``
  [A/M]; the model declares it by starting the description with ``[A/M]``) is listed in the
  model description's ``VendorAnnotations``, ``<Tool name="servo-line"><Metadata><UnitTemplates>`` with a
  ``<Template variable="Kp" unit="A/M"/>`` each (:mod:`fmus._model_description`).

FMU state: the slave can get, set and serialise its state (``canGetAndSetFMUstate``,
``canSerializeFMUstate``), as rollback-capable masters need. The state is everything that
defines the slave's future, which is far more than its FMI variables: the model object with
its internal states (a line's nodes and friction terms, integrator states, the stick-slip mode,
a controller's memory and noise generator), the parameter values, the inputs held and the
start time. See :meth:`ComponentSlave._get_fmu_state`.
"""

from __future__ import annotations

import ctypes
import json
import math
import operator
import pickle
from typing import Any
from xml.etree.ElementTree import Element

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from models.host import ModelHost
from models.interface import Model, StepError
from models.parameters import ParameterError
from models.volume import DEFAULT_STEP

from ._model_description import UNITS, completed

DEFAULT_STEPS = 175
REJECTION = "servoLineRejection"
"""The log category of a rejected parameter, whose message is JSON."""

AUTHOR = "servo-line project"
VERSION = "0.1.0"



def keep_module_alive(namespace: dict) -> None:
    """Work around pythonfmu 0.7.0 releasing one reference too many to the slave module's globals.

    When it instantiates a slave, pythonfmu's binary (``findClass``) re-executes the slave
    module's code in the module's globals and then ``Py_DECREF``s that dictionary, which it only
    borrowed. A module whose dictionary is referenced by nothing else (a slave that only
    subclasses this base) is freed after the first instance, and the second ``fmi2Instantiate``
    fails with "module has no attribute". Called at the top level of each slave module, this runs
    on the import and again inside every ``findClass``, just before the faulty decrement, and adds
    the reference it takes away.

    Only pythonfmu's binary needs it (the Windows one, a build without a C compiler, the
    benchmark's stock FMUs): the project's binary imports the slave module once per process, as
    any import, and never executes it again, so there this adds one reference, once, to a module
    that ``sys.modules`` keeps anyway.
    """
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))


_PYTHON_TYPES = {"float": float, "int": int, "str": str, "bool": bool}

STATE_TAG = "servo-line FMU state"
"""Opens a state's header line, ``"<tag> <model> <version> <package>\\n"``, which is checked before
the state is unpickled."""
PACKAGE = __name__.partition(".")[0]
"""The package this module was imported from: inside an FMU its build's (``servo_line_<hash>``,
``build_fmus.stage_package``), ``fmus`` in the source tree. A state names it, since its pickle
names the model's classes by their modules in it: another build's state is refused, not unpickled."""


class ComponentSlave(Fmi2Slave):
    """FMI 2.0 co-simulation slave around the :class:`~models.interface.Model` ``model_class``."""

    model_class: type[Model]
    author = AUTHOR
    version = VERSION
    log_categories = {**Fmi2Slave.log_categories,
                      REJECTION: "a rejected parameter, as JSON: parameter, value, unit, rule, message"}
    # 175 steps of the defaults' Courant step (about 0.01 s): a whole number, so that a host that
    # runs the default experiment ends on a step the fixed-step components take.
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=DEFAULT_STEPS * DEFAULT_STEP,
                                           step_size=DEFAULT_STEP)

    def __init__(self, **kwargs: Any):
        super().__init__(**kwargs)
        cls = self.model_class
        self.description = cls.DESCRIPTION
        self._parameters_type = cls.Parameters
        self._units: dict[str, str] = {}
        # The model's life cycle (models.host). Until initialisation ends, its provisional model
        # is restarted from the parameters and inputs set so far when one changes and the outputs
        # are read again (libcosim reads them in initialisation mode to propagate start values),
        # with the defaults while the parameters are invalid.
        self._host = ModelHost(cls)
        self._stale = True
        self._get: dict[int, Any] = {}
        self._set: dict[int, Any] = {}
        self._attrs: dict[int, str] = {}  # value reference -> model attribute, for inputs and outputs
        self._input_attrs = {v.attr for v in cls.INPUTS}
        self._fast_get: dict[tuple, Any] = {}
        self._fast_set: dict[tuple, tuple] = {}

        for f in cls.Parameters.declarations():
            kind = _PYTHON_TYPES[f.type if isinstance(f.type, str) else f.type.__name__]
            choices = f.metadata["rule"].choices
            if choices:  # a choice: an FMI Integer numbering the names from 1 (fmus._model_description)
                variable = Integer(f.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                   description=f.metadata["description"], getter=self._item_getter(f.name, choices),
                                   setter=self._item_setter(f.name, choices))
            else:
                variable = {float: Real, int: Integer, str: String, bool: Boolean}[kind](
                    f.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                    description=f.metadata["description"],
                    getter=self._value_getter(f.name), setter=self._value_setter(f.name, kind))
            self._register(variable, f.metadata["unit"] if kind is float else None)
        for v in cls.CALCULATED:
            self._register(Real(v.name, causality=Fmi2Causality.calculatedParameter,
                                variability=Fmi2Variability.fixed, initial=Fmi2Initial.calculated,
                                description=v.description, getter=self._calculated_getter(v.name)), v.unit)
        for v in cls.INPUTS:
            self._register(Real(v.name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                                description=v.description, getter=self._model_getter(v.attr),
                                setter=self._model_setter(v.attr)), v.unit, v.attr)
        for v in cls.OUTPUTS:
            self._register(Real(v.name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                description=v.description, getter=self._model_getter(v.attr)), v.unit, v.attr)

    # --- variable plumbing ------------------------------------------------------------------
    def _register(self, variable, unit: str | None, attr: str | None = None) -> None:
        self.register_variable(variable, nested=False)
        if attr is not None:
            self._attrs[variable.value_reference] = attr
        if unit is not None:
            if unit not in UNITS:
                raise ValueError(f"{self.model_class.__name__}: variable {variable.name} has unit {unit!r}, "
                                 f"which fmus/_component.py does not define")
            self._units[variable.name] = unit
        self._get[variable.value_reference] = variable.getter
        if variable.setter is not None:
            self._set[variable.value_reference] = variable.setter

    def _value_getter(self, name: str):
        return lambda: self._host.values[name]

    def _value_setter(self, name: str, kind: type):
        def setter(value):
            self._host.values[name] = kind(value)
            self._stale = not self._host.started
        return setter

    def _item_getter(self, name: str, choices: tuple[str, ...]):
        """A choice parameter's number, 1 to n in the order of ``choices``, from its name (a
        number set out of range stays as it was set, for the rule to reject)."""
        def getter():
            value = self._host.values[name]
            return choices.index(value) + 1 if value in choices else value
        return getter

    def _item_setter(self, name: str, choices: tuple[str, ...]):
        """Sets a choice parameter's name from its number; a number that names no choice is kept
        as it is, so that ``fmi2ExitInitializationMode`` rejects it with the valid names."""
        def setter(value):
            item = int(value)
            self._host.values[name] = choices[item - 1] if 1 <= item <= len(choices) else item
            self._stale = not self._host.started
        return setter

    def _calculated_getter(self, name: str):
        return lambda: self._host.calculated(name)  # NaN if invalid: exit_initialization_mode says why

    def _model_getter(self, attr: str):
        return lambda: getattr(self._host.model, attr)

    def _model_setter(self, attr: str):
        def setter(value):
            self._host.set_input(attr, value)
            if not self._host.started:
                self._stale = True
        return setter

    # Fast paths for the master's per-step traffic (pythonfmu's own loop checks types per call).
    # The project's binary passes the same tuple of value references for the same request, so a
    # request of model variables only is answered by one attrgetter, made once per tuple.
    def get_real(self, vrs):
        if self._stale:
            self._start_provisional()
        fast = self._fast_get.get(vrs) if type(vrs) is tuple else None
        if fast is None:
            fast = self._fast_getter(vrs)
        return fast(self._host.model)

    def set_real(self, vrs, values):
        attrs = self._fast_set.get(vrs) if self._host.started and type(vrs) is tuple else None
        if attrs is None:
            attrs = self._fast_setter(vrs)
        if attrs:  # inputs of the model, after initialisation: nothing else to keep
            model = self._host.model
            for attr, value in zip(attrs, values):
                setattr(model, attr, value)
            return
        put = self._set
        for vr, value in zip(vrs, values):
            put[vr](value)

    def _fast_getter(self, vrs):
        attrs = [self._attrs.get(vr) for vr in vrs]
        if all(attrs) and type(vrs) is tuple:
            if len(self._fast_get) > 256:  # a host asking for ever new combinations: start over
                self._fast_get.clear()
            one = operator.attrgetter(*attrs)
            fast = (lambda model: (one(model),)) if len(attrs) == 1 else one
            self._fast_get[vrs] = fast
            return fast
        get = self._get
        return lambda model: [float(get[vr]()) for vr in vrs]

    def _fast_setter(self, vrs):
        attrs = tuple(self._attrs.get(vr) for vr in vrs)
        if self._host.started and type(vrs) is tuple and all(a in self._input_attrs for a in attrs):
            if len(self._fast_set) > 256:
                self._fast_set.clear()
            self._fast_set[vrs] = attrs
            return attrs
        return ()

    # --- life cycle ---------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time: float | None = None, *args: Any) -> None:
        self._host.start_time = float(start_time)
        self._host.stop_time = math.inf if stop_time is None else float(stop_time)
        self._stale = not self._host.started

    def exit_initialization_mode(self) -> None:
        params = self._host.parameters()
        problems = params.problems()
        if problems:
            for problem in problems:
                self._error(f"{self.instance_name}: parameter {problem}")
                self._error(json.dumps({"parameter": problem.name, "value": problem.value, "unit": problem.unit,
                                        "rule": problem.text, "message": str(problem)}, default=repr), REJECTION)
            raise ParameterError(self._parameters_type.component, problems)
        try:
            self._host.restart(params)
        except Exception as e:  # the FMI boundary: say why, then fail as pythonfmu can (fmi2Fatal)
            self._error(f"{self.instance_name}: cannot set up the model from its parameters: {e!r}")
            raise
        self._host.started, self._stale = True, False

    def _start_provisional(self) -> None:
        """The outputs before initialisation ends (see ``__init__``)."""
        self._stale = False
        try:
            params = self._host.parameters()
            if params.problems():
                params = self._parameters_type()
        except (ArithmeticError, ValueError, TypeError):
            params = self._parameters_type()
        try:
            self._host.restart(params)
        except Exception as e:  # the FMI boundary: exit_initialization_mode reports the parameters
            self._error(f"{self.instance_name}: no start values yet: {e!r}")

    def do_step(self, current_time: float, step_size: float) -> bool:
        return self._reported(self._host.step, current_time, step_size)

    def _after_kernel_step(self, code: int, current_time: float, step_size: float) -> bool:
        """:meth:`do_step` after the project's binary stepped the model's kernel (:meth:`_kernel_table`)
        and it returned ``code``: what the kernel left to Python, reported as ``do_step`` would."""
        host = self._host
        return self._reported(lambda t, h: host.after_kernel(code, t, h), current_time, step_size)

    def _kernel_table(self):
        """The model's compiled step for the project's binary, once initialisation has ended.

        Returns
        -------
        tuple or None
            ``(step, refresh, model, size, table)``: the addresses of the kernel's C functions
            (:meth:`models.interface.Model.kernel`), the model (which the binary holds while it
            uses the addresses), and ``table`` = ``[vr, address, ...]`` of every input and output,
            ``size`` one more than the largest value reference; ``None`` where there is no kernel
            (the pure path) or initialisation has not ended. After ``fmi2SetFMUstate`` the model
            is another: the binary asks again.
        """
        kernel = self._host.kernel()
        if kernel is None:
            return None
        step, refresh, _, variables = kernel
        table = [item for vr, attr in sorted(self._attrs.items()) if attr in variables for item in (vr, variables[attr])]
        return step, refresh, self._host.model, max(self._attrs) + 1, table

    def _reported(self, step, current_time: float, step_size: float) -> bool:
        """``step(t, h)`` of the host, with what it says logged (a refused step: False; the
        warnings once each, at warning level)."""
        try:
            for warning in step(current_time, step_size):
                self.log(f"{self.instance_name}: {warning}".replace("%", "%%"), Fmi2Status.warning)
        except StepError as e:
            self._error(f"{self.instance_name} at t = {current_time:.9g} s: {e}")
            return False
        except Exception as e:  # the FMI boundary: report, never crash the host
            self._error(f"{self.instance_name} at t = {current_time:.9g} s: internal error {e!r}")
            return False
        return True

    def _error(self, message: str, category: str | None = None) -> None:
        """Log at error level. FMI log messages are printf formats (hosts format them), so a
        literal '%' is written '%%'."""
        self.log(message.replace("%", "%%"), Fmi2Status.error, category)

    # --- FMU state ----------------------------------------------------------------------------
    def _get_fmu_state(self) -> bytes:
        """The slave's state for ``fmi2GetFMUstate``: its header line, then the pickled
        parameter values, start time, inputs set so far, model object and whether initialisation
        has ended.

        pythonfmu's C++ keeps the returned object itself as the ``fmi2FMUstate`` (and releases it
        in ``fmi2FreeFMUstate``), so it must not change when the slave steps on. Pickled bytes
        are immutable and a deep copy of everything (numpy arrays, the noise generator's bit
        state), and they are already the serialised form: serialising is the identity.
        """
        return self._state_header() + pickle.dumps(self._host.state(), protocol=pickle.HIGHEST_PROTOCOL)

    def _set_fmu_state(self, state: bytes) -> None:
        """Restore a state of :meth:`_get_fmu_state`. Unpickling makes new objects, so a state
        can be restored any number of times."""
        header = self._checked_header(state)
        self._host.restore(pickle.loads(state[len(header):]))
        self._stale = False

    def _fmu_state_started(self) -> bool:
        """Whether the state set last had ended initialisation (the binary's calling-sequence state
        after ``fmi2SetFMUstate``: a step may follow)."""
        return self._host.started

    @classmethod
    def _fmu_state_to_bytes(cls, state: bytes) -> bytes:
        """``fmi2SerializeFMUstate``: a state is its own serialised form."""
        return state

    @classmethod
    def _fmu_state_from_bytes(cls, state: bytes) -> bytes:
        """``fmi2DeSerializeFMUstate``: the bytes are the state once their header says they are
        one of this FMU's. They are unpickled when the state is set, so, as any pickle, they must
        come from a trusted source (a state this FMU serialised)."""
        cls._checked_header(state)
        return state

    @classmethod
    def _state_header(cls) -> bytes:
        return f"{STATE_TAG} {cls.model_class.__name__} {VERSION} {PACKAGE}\n".encode()

    @classmethod
    def _checked_header(cls, state: bytes) -> bytes:
        header = cls._state_header()
        if not state.startswith(header):
            first = bytes(state[:80]).split(b"\n", 1)[0]
            raise ValueError(f"not a state of this FMU: a {cls.model_class.__name__} state begins "
                             f"{header!r}, this one {first!r}")
        return header

    # --- model description --------------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        # The slave that implements the state declares it, whoever builds the FMU; a component
        # with a fixed step (a line, a volume: its time_step) cannot change it between steps.
        fixed_step = any(f.name == "time_step" for f in self._parameters_type.declarations())
        options = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True,
                   "canHandleVariableCommunicationStepSize": not fixed_step, **(model_options or {})}
        root = super().to_xml(options)
        variables = list(self.vars.values())
        bounds = {f.name: f.metadata["rule"] for f in self._parameters_type.declarations()}
        choices = {name: rule.choices for name, rule in bounds.items() if rule.choices}
        completed(root, variables, self._units, bounds, self.model_class.FEEDTHROUGH, choices)
        return root
