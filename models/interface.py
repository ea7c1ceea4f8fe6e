"""The interface a component model offers: its inputs, outputs and wave-coupled ports.

A model is a plain Python object with attributes for its inputs and outputs and a
``step(t, h)`` that reads the inputs and writes the outputs. :class:`Var` names each attribute
with the structured name it carries outside (``"A.p"`` for attribute ``p_A``: a TLM port's
variable ``<port>.<v>`` lives in attribute ``<v>_<port>``), its SI unit and description.

TLM ports (DESIGN section 2): a **C-type** port (line end, volume) publishes the characteristic
wave ``c`` [Pa] and impedance ``Zc`` [Pa*s/m^3] and takes ``p``, ``q`` in; a **Q-type** port
(valve, cylinder, source) takes ``c``, ``Zc`` in and publishes ``p`` [Pa] and ``q`` [m^3/s].
``q`` is always the flow from the C-type side into the Q-type side, so a connection is four
plain equalities. A Q-type port whose ``Zc`` starts at 0 is optional (a valve's P and T): left
unconnected, its ``Zc`` stays 0 and the component keeps an ideal boundary there.

Timing: the wave ``c`` a C-type port publishes at communication point ``t_n`` is the one that
arrives at the port at ``t_{n+1}`` (it left the neighbouring node at ``t_n``); the one published
at ``t_{n-1}`` arrived at ``t_n``. A Q-type component therefore integrates its step with the
wave interpolated linearly between the two, and meets ``p = c - Zc q`` with the new wave exactly
at the end of the step. (Holding the new wave over the whole step, as DESIGN section 2 first
describes it, applies it up to one step early; on a coarse step, e.g. a 100-inch line in 8
sections, that makes the response visibly early.)
"""

from __future__ import annotations

import math

import cython

from .constants import ATMOSPHERIC_PRESSURE
from .variables import (FLOW, IMPEDANCE, OPTIONAL_PORT_IMPEDANCE, PA, Var, c_port, port_kinds, ports,  # noqa: F401
                        q_port)

# What a model's compiled ``_kernel`` returns (compiled, the enum of interface.pxd):
# KERNEL_DONE: it took the step and nothing needs Python; KERNEL_PYTHON: it took nothing and the
# step needs Python (``_after_kernel`` takes it: a model or a configuration without a kernel, a
# step of another size, a non-finite input; the state is unchanged); KERNEL_CHECK: it took the
# step and Python must look at the outputs (one is not finite, or a port is below vacuum:
# ``_after_kernel`` raises or notes it).
if not cython.compiled:
    KERNEL_DONE, KERNEL_PYTHON, KERNEL_CHECK = 0, 1, 2


@cython.cclass
class Model:
    """Base of the component models: the declared interface, the life cycle and the kernel.

    Subclasses set ``Parameters`` (a :class:`~models.parameters.Parameters` dataclass),
    ``INPUTS``, ``OUTPUTS``, optionally ``CALCULATED`` (values computed from the parameters
    alone, read from the ``Parameters`` object) and ``FEEDTHROUGH`` (outputs that depend on
    inputs at the same instant), and implement ``step``. A step checks what it produced: a
    non-finite output raises :class:`StepError` (:func:`non_finite_outputs` says which, from what
    inputs), a Q-type port below vacuum is noted in :attr:`warnings` (:func:`note_vacuum`).

    The kernel (:mod:`models._compiled`): a model whose step is typed implements ``_kernel(t, h)``,
    which takes the step without Python and returns :data:`KERNEL_DONE`, :data:`KERNEL_PYTHON`
    or :data:`KERNEL_CHECK`, and ``_after_kernel(code, t, h)``, which does in Python what the
    kernel left to it; its ``step`` is the two in turn, so that the kernel is the one
    implementation of the step whoever calls it. Compiled, :meth:`kernel` gives a C caller (the
    master's loop, the FMU binary) the kernel's entry point and the addresses of the variables.
    """

    # (class attributes without annotations: in a compiled class an annotation declares a C field)
    Parameters = None
    INPUTS = ()
    OUTPUTS = ()
    CALCULATED = ()
    FEEDTHROUGH = {}
    DESCRIPTION = ""

    def __init__(self, params):
        """Check the parameters and set every input to its declared start value.

        Parameters
        ----------
        params : Parameters
            The component's parameters (an instance of the subclass's ``Parameters``).

        Raises
        ------
        ParameterError
            If a parameter breaks its rule; it lists every problem found.
        """
        self.params = params.check()
        for v in self.INPUTS:
            setattr(self, v.attr, v.start)
        self.warnings: list[str] = []
        """What the component saw that its physics does not cover (a pressure below vacuum)."""
        self._below_vacuum: set[str] = set()
        self._noted = 0  # the ports the kernel has flagged below vacuum, a bit each
        self.stop_time = math.inf
        """[s] The experiment's stop time, where the host gave one (``fmi2SetupExperiment``): a
        fixed-step component takes a shorter last step that ends there (:func:`is_last_step`)."""

    def start(self, t0: float) -> None:
        """Set the outputs for the start time from the inputs held then.

        A master sets a Q-type port's ``c`` and ``Zc`` before the component's initialisation
        ends, so its initial ``q = (c - p)/Zc`` is consistent with the connected component.

        Parameters
        ----------
        t0 : float
            [s] the start time.
        """

    def step(self, t: float, h: float) -> None:
        """Advance from ``t`` to ``t + h`` with the inputs held; write the outputs for ``t + h``.

        The kernel, then Python for what it left (a model without a kernel overrides this).

        Parameters
        ----------
        t : float
            [s] the communication point the step starts from.
        h : float
            [s] the communication step.

        Raises
        ------
        StepError
            If the step cannot be taken (the subclasses say when).
        """
        code = self._kernel(t, h)
        if code != KERNEL_DONE:
            self._after_kernel(code, t, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """The compiled step (module docstring of :mod:`models._compiled`); here: none."""
        return KERNEL_PYTHON

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _refresh(self) -> cython.void:
        """Bring the outputs that feed through from the inputs up to date (``FEEDTHROUGH``)."""

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _newly_below_vacuum(self, p: cython.double, port: cython.int) -> cython.bint:
        """Whether the pressure ``p`` of the Q-type port numbered ``port`` is below vacuum for the
        first time (:func:`note_vacuum` notes a port once: a kernel flags it once)."""
        if p < VACUUM_PA and not (self._noted & (1 << port)):
            self._noted |= 1 << port
            return True
        return False

    def _after_kernel(self, code: int, t: float, h: float) -> None:  # pragma: no cover - abstract
        """Do in Python what ``_kernel`` returned ``code`` for (:data:`KERNEL_PYTHON`,
        :data:`KERNEL_CHECK`), for the step from ``t`` by ``h``."""
        raise NotImplementedError(f"{type(self).__name__} has neither a kernel nor a step of its own")

    def _kernel_variables(self) -> dict[str, int]:
        """The address of each input and output attribute the kernel keeps (compiled only:
        ``cython.cast(cython.Py_ssize_t, cython.address(self.p_a))`` each)."""
        return {}

    def kernel(self):
        """The compiled step for a caller in C, or ``None`` (pure path, or no kernel here).

        Returns
        -------
        tuple or None
            ``(step, refresh, model, variables)``: the addresses of the C functions
            ``int step(void *model, double t, double h)`` and ``void refresh(void *model)``, the
            model's address (valid while this object lives) and ``{attribute: address of its
            double}`` for every input and output. The codes are :data:`KERNEL_DONE`,
            :data:`KERNEL_PYTHON` and :data:`KERNEL_CHECK`; for the last two the caller calls
            ``_after_kernel(code, t, h)`` (with the GIL). ``None`` too for a class whose
            ``step`` is its own, not the kernel's (a subclass or a test that replaces it).
        """
        if not cython.compiled or type(self).step is not Model.step:  # a step of its own (a subclass's): Python
            return None
        variables = self._kernel_variables()
        if any(v.attr not in variables for v in self.INPUTS + self.OUTPUTS):
            return None
        return (_function_address(0), _function_address(1), id(self), variables)

    @classmethod
    def ports(cls) -> dict[str, str]:
        """The model's TLM ports and their types.

        Returns
        -------
        dict of str to str
            ``{port: "C" | "Q"}`` (:func:`port_kinds` of the declared variables).
        """
        return port_kinds(cls.INPUTS, cls.OUTPUTS)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _kernel_entry(model: cython.p_void, t: cython.double, h: cython.double) -> cython.int:
    """The C entry point of every model's kernel: ``model`` is the model object."""
    return cython.cast(Model, model)._kernel(t, h)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _refresh_entry(model: cython.p_void) -> cython.void:
    """The C entry point of every model's ``_refresh``."""
    cython.cast(Model, model)._refresh()


def _function_address(which: int) -> int:
    """The address of :func:`_kernel_entry` (0) or :func:`_refresh_entry` (1), compiled only."""
    if which == 0:
        return cython.cast(cython.Py_ssize_t, _kernel_entry)
    return cython.cast(cython.Py_ssize_t, _refresh_entry)


VACUUM = -ATMOSPHERIC_PRESSURE
"""[Pa] gauge: a port pressure below it is below absolute zero (the oil would cavitate first)."""
VACUUM_PA = VACUUM  # the same, a C double compiled (interface.pxd), for the compiled steps


def note_vacuum(model: Model, t: float) -> None:
    """Note in ``model.warnings``, once per port, each Q-type port whose pressure is below vacuum.

    A model calls it when one of its port pressures is below :data:`VACUUM` (its cavitation is
    off, so the results from then on are not physical).

    Parameters
    ----------
    model : Model
        The component whose outputs are looked at.
    t : float
        [s] the time of the pressures, quoted in the warning.
    """
    for v in model.OUTPUTS:
        port, _, var = v.name.rpartition(".")
        if var != "p" or model.ports().get(port) != "Q" or v.name in model._below_vacuum:
            continue
        p = getattr(model, v.attr)
        if p < VACUUM:
            model._below_vacuum.add(v.name)
            model.warnings.append(f"{v.name} = {p / 1e6:.4g} MPa gauge at t = {t:.6g} s, below vacuum "
                                  f"({VACUUM / 1e6:.4g} MPa gauge): the oil would cavitate there (cavitation: dvcm "
                                  f"bounds it), so the results from then on are not physical")


def non_finite_outputs(model: Model, t: float, h: float) -> StepError:
    """The error for a step that produced a non-finite output: which, and from what inputs.

    Parameters
    ----------
    model : Model
        The component after its step.
    t, h : float
        [s] the step's start and length.

    Returns
    -------
    StepError
        To raise; its message names each bad output and lists the inputs.
    """
    bad = [f"{v.name} = {getattr(model, v.attr)!r}" for v in model.OUTPUTS
           if not math.isfinite(getattr(model, v.attr))]
    if not bad:  # finite each, but so large that their sum overflows
        bad = [f"{v.name} = {getattr(model, v.attr):.3g}" for v in model.OUTPUTS
               if abs(getattr(model, v.attr)) > 1e300]
    values = [getattr(model, v.attr) for v in model.INPUTS]
    inputs = ", ".join(f"{v.name} = {x:.6g}" for v, x in zip(model.INPUTS, values)) or "none"
    finite = "finite" if all(math.isfinite(x) for x in values) else "non-finite"
    return StepError(f"{', '.join(bad)} after the step from t = {t:.9g} s to {t + h:.9g} s, from {finite} inputs "
                     f"({inputs}): the state overflowed; a parameter or an input is far outside its physical range")


class StepError(RuntimeError):
    """A ``step`` that cannot be taken (wrong step size, unconnected port, non-finite state).

    The message says which variable, its value, and what to change.
    """


STEP_RELATIVE_TOLERANCE = 1e-6
"""A ``step`` may differ from a component's fixed step by this fraction ..."""
STEP_ABSOLUTE_TOLERANCE = 1e-9
"""... or by this many seconds: masters that count time in whole nanoseconds round the step to
1 ns (libcosim), an error of at most 0.5 ns."""


ROUNDING_STEP = 1e-9
"""[s] A step this short is a master's rounding at the end of a run (a stop time a hair past a
whole number of steps, 4.3e-17 s in OMSimulator): a fixed-step component takes it as a no-op."""


def is_last_step(t: float, h: float, required: float, stop_time: float) -> bool:
    """Whether the step from ``t`` by ``h`` [s], shorter than a fixed-step component's step
    ``required`` and longer than a rounding leftover (:data:`ROUNDING_STEP`), is taken as a
    master's last: one that ends at the ``stop_time`` it gave in ``fmi2SetupExperiment`` (within
    the step tolerances), or any such step where it gave none (``inf``): OMSimulator gives none
    and runs every SSP to 1 s, which a fixed step seldom divides (a last step of 9.14e-6 s of
    5.70e-5 s for the step response). A component asks once it has stepped (a first step of
    another size it fits itself to), and then refuses any further step (:func:`refuse_after_last_step`)."""
    tolerance = max(STEP_RELATIVE_TOLERANCE * required, STEP_ABSOLUTE_TOLERANCE)
    return ROUNDING_STEP < h < required - tolerance and (stop_time == math.inf or abs(t + h - stop_time) <= tolerance)


def refuse_after_last_step(t: float, h: float, ended_at: float) -> None:
    """Refuse a step from ``t`` by ``h`` [s] (but a rounding leftover) of a component that took
    a master's shorter last step (:func:`is_last_step`) to ``ended_at`` [s] (NaN: none taken).

    Raises
    ------
    StepError
        Saying where its last step ended.
    """
    if ended_at == ended_at and h > ROUNDING_STEP:
        raise StepError(f"step {h:.9g} s from t = {t:.9g} s after a step shorter than this component's, taken as the "
                        f"master's last (to {ended_at:.9g} s): its fixed step cannot go on from there")


def require_step(h: float, required: float, why: str, remedy: str, fit=None) -> bool:
    """Whether to take a step ``h`` of a component with the fixed step ``required``.

    Parameters
    ----------
    h : float
        [s] the step the master asks for.
    required : float
        [s] the component's step.
    why : str
        Where ``required`` comes from, for the message.
    remedy : str
        How else to make them agree, for the message.
    fit : callable, optional
        For a component that has not advanced yet: ``fit(h)`` fits it to the step ``h`` (a host
        that steps at a fixed step of its own, shorter or longer) and returns whether it could
        (a line not to a step longer than its wave travel time).

    Returns
    -------
    bool
        ``True`` if they agree within the tolerances or the component fitted itself to ``h``,
        ``False`` for a rounding leftover of at most :data:`ROUNDING_STEP` (a no-op).

    Raises
    ------
    StepError
        For any other ``h``.
    """
    if abs(h - required) <= max(STEP_RELATIVE_TOLERANCE * required, STEP_ABSOLUTE_TOLERANCE):
        return True
    if 0.0 <= h <= ROUNDING_STEP:
        return False
    if fit is not None and fit(h):
        return True
    raise StepError(f"step {h:.9g} s differs from the step this component needs, {required:.9g} s ({why}); "
                    f"set the master's step to {required:.9g} s, or {remedy}")


def require_connected(t: float, **impedances: float) -> None:
    """Check that a C-type component (a line or a volume) is connected to each Q-type port.

    Parameters
    ----------
    t : float
        [s] the time, for the message.
    **impedances : float
        [Pa*s/m^3] each port's ``Zc`` input by port name, e.g. ``A=zA``.

    Raises
    ------
    StepError
        For the first port whose ``Zc`` is not positive.
    """
    for port, z in impedances.items():
        if not z > 0:
            raise StepError(f"{port}.Zc = {z:g} Pa.s/m3 at t = {t:.9g} s: port {port} needs a C-type component "
                            f"(a line or a volume) connected to it")


def non_finite_inputs(model: Model, t: float) -> StepError:
    """The error for a step whose inputs are not all finite.

    Parameters
    ----------
    model : Model
        The component about to step.
    t : float
        [s] the step's start.

    Returns
    -------
    StepError
        To raise; its message names each non-finite input and its value.
    """
    bad = [f"{v.name} = {getattr(model, v.attr)!r}" for v in model.INPUTS
           if not math.isfinite(getattr(model, v.attr))]
    return StepError(f"non-finite input at t = {t:.9g} s: " + ", ".join(bad))
