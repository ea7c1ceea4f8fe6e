"""Pressure and flow boundary sources, Q-type components with one TLM port ``port``.

A pressure source imposes ``p``; the flow follows from the connected C-type component's wave,
``q = (c - p) / Zc`` (DESIGN section 2). A flow source delivers ``Q`` into the connected
component, so the port flow (from the C-type side into the source) is ``q = -Q`` and the
pressure ``p = c - Zc q = c + Zc Q``. ``Q = 0`` is a blocked (closed) end.

Each holds ``initial_*`` before ``start_time`` and the set value from then on, so a step at
``t = 0`` is the default; a flow source whose flow steps to 0 is an instantaneous valve closure.

With ``cavitation: dvcm`` a flow source's port cannot fall below the vapour pressure ``p_v =
vapour_pressure - atmospheric_pressure``: where ``c + Zc Q`` would be below it, the port holds
``p_v``, takes the flow ``q = (c - p_v)/Zc`` the wave brings, and a vapour cavity at the port
grows at ``-(q + Q)`` (the flow the line draws from the port, ``-q``, less what the source
delivers, ``Q``) until it collapses (:class:`models.cavitation.PortCavity`, the DVCM of Wylie &
Streeter 1993 ch. 8 at a boundary); its volume is the output ``cavity_volume``.

The outputs at the start time are computed from the wave the connected component publishes
then (the master sets it before initialisation ends), so a step at ``t = 0`` sends the full wave
into the line from the first step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cython
from cython.cimports.libc.math import isfinite

from . import constants as k
from .cavitation import (PortCavity, atmospheric_pressure_param, cavitation_param, vapour_pressure_gauge,
                         vapour_pressure_param)
from .interface import (Model, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from .parameters import FINITE, GAUGE_PRESSURE, Parameters, param

if not cython.compiled:  # compiled: cimported (sources.pxd)
    from .interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON
    from .waves import port_flow, port_pressure


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def stepped(t: cython.double, start: cython.double, after: cython.double, before: cython.double) -> cython.double:
    """``after`` from ``start`` on, ``before`` until then: a source's value at ``t``."""
    return after if t >= start else before


_PORT = ports(q_port("port", "the source"))
"""The sources' one Q-type port's inputs and outputs (made out here: in the compiled classes the
name ``q_port`` is their attribute)."""


@cython.cclass
class Source(Model):
    """The common part of the ideal sources: the one Q-type port, its checks and the kernel's
    protocol; a subclass's ``_impose`` sets the port from the wave at the end of the step."""

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Impose the value of ``t + h`` at the port, with the new wave (any step). A non-finite
        input or no C-type component connected is :meth:`_after_kernel`'s, as is a non-finite
        output or a pressure below vacuum."""
        if not isfinite(self.c_port + self.Zc_port) or not self.Zc_port > 0:
            return KERNEL_PYTHON
        self._impose(t + h, h)
        if not isfinite(self.p_port + self.q_port) or self._newly_below_vacuum(self.p_port, 0):
            return KERNEL_CHECK
        return KERNEL_DONE

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _impose(self, t: cython.double, h: cython.double) -> cython.void:
        """Set ``p_port``, ``q_port`` at ``t``, the end of a step of ``h``, from the wave held (the
        subclasses')."""

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """Report what the kernel found, or take a cavity's step (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            If the wave or impedance is not finite, no C-type component is connected, or the
            port's flow or pressure overflows.
        """
        if code == KERNEL_PYTHON:
            self._check_port(t)
        if not math.isfinite(self.p_port + self.q_port):
            raise non_finite_outputs(self, t, h)
        note_vacuum(self, t + h)

    def _check_port(self, t: float) -> tuple[float, float]:
        """The port's ``c``, ``Zc``, checked finite and connected (StepError otherwise)."""
        c, z = self.c_port, self.Zc_port
        if not math.isfinite(c + z):
            raise non_finite_inputs(self, t)
        if not z > 0:
            require_connected(t, port=z)
        return c, z

    def _kernel_variables(self) -> dict[str, int]:
        return {"c_port": cython.cast(cython.Py_ssize_t, cython.address(self.c_port)),
                "Zc_port": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_port)),
                "p_port": cython.cast(cython.Py_ssize_t, cython.address(self.p_port)),
                "q_port": cython.cast(cython.Py_ssize_t, cython.address(self.q_port)),
                "cavity_volume": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume))}


@dataclass(frozen=True)
class PressureSourceParameters(Parameters):
    """Parameters of an ideal pressure source (default: the thesis's supply pressure)."""

    component = "PressureSource"

    pressure: float = param(k.SUPPLY_PRESSURE, "Pa", "pressure imposed from start_time on", GAUGE_PRESSURE)
    initial_pressure: float = param(0.0, "Pa", "pressure imposed before start_time", GAUGE_PRESSURE)
    start_time: float = param(0.0, "s", "time at which the pressure steps to `pressure`", FINITE)

    def value(self, t: float) -> float:
        """The imposed pressure.

        Parameters
        ----------
        t : float
            [s] time.

        Returns
        -------
        float
            [Pa] ``pressure`` from ``start_time`` on, ``initial_pressure`` before.
        """
        return float(stepped(t, self.start_time, self.pressure, self.initial_pressure))


@cython.cclass
class PressureSource(Source):
    """Ideal pressure source (see the module docstring)."""

    Parameters = PressureSourceParameters
    DESCRIPTION = "Ideal pressure source (Q-type TLM port 'port')"
    INPUTS, OUTPUTS = _PORT

    def __init__(self, params: PressureSourceParameters):
        super().__init__(params)
        p = self.params
        self._start, self._after, self._before = p.start_time, p.pressure, p.initial_pressure
        self.p_port = self.q_port = self.cavity_volume = 0.0

    def start(self, t0: float) -> None:
        """Impose the pressure of ``t0`` [s]; the flow follows from the wave then."""
        self.p_port = self.params.value(t0)
        self.q_port = port_flow(self.c_port, self.p_port, self.Zc_port)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _impose(self, t: cython.double, h: cython.double) -> cython.void:
        """The pressure of ``t``; the flow follows from the new wave."""
        self.p_port = stepped(t, self._start, self._after, self._before)
        self.q_port = port_flow(self.c_port, self.p_port, self.Zc_port)


@dataclass(frozen=True)
class FlowSourceParameters(Parameters):
    """Parameters of an ideal flow source (default: a blocked end, no flow)."""

    component = "FlowSource"

    flow: float = param(0.0, "m3/s", "flow delivered into the connected component from start_time on", FINITE)
    initial_flow: float = param(0.0, "m3/s", "flow delivered before start_time", FINITE)
    start_time: float = param(0.0, "s", "time at which the flow steps to `flow`", FINITE)
    cavitation: str = cavitation_param("at the port, where c + Zc*Q would fall below vapour_pressure")
    vapour_pressure: float = vapour_pressure_param()
    atmospheric_pressure: float = atmospheric_pressure_param()

    def value(self, t: float) -> float:
        """The delivered flow.

        Parameters
        ----------
        t : float
            [s] the time asked about.

        Returns
        -------
        float
            [m^3/s] ``flow`` from ``start_time`` on, ``initial_flow`` before.
        """
        return float(stepped(t, self.start_time, self.flow, self.initial_flow))


@cython.cclass
class FlowSource(Source):
    """Ideal flow source; with zero flow a blocked end (see the module docstring)."""

    Parameters = FlowSourceParameters
    DESCRIPTION = "Ideal flow source, a blocked end at zero flow (Q-type TLM port 'port')"
    INPUTS, OUTPUTS = _PORT
    OUTPUTS = OUTPUTS + (Var("cavity_volume", "m3", "volume of the vapour cavity at the port (cavitation "
                             "'dvcm'; 0 without)"),)

    def __init__(self, params: FlowSourceParameters):
        """Set the source up; with cavitation its port's cavity, and the steps that keep it.

        Parameters
        ----------
        params : FlowSourceParameters
            The source's parameters.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule.
        """
        super().__init__(params)
        self.cavity_volume = 0.0
        self.p_port = self.q_port = 0.0
        p = self.params
        self._start, self._after, self._before = p.start_time, p.flow, p.initial_flow
        self._cavitating = p.cavitation != "none"
        self._cavity = PortCavity(vapour_pressure_gauge(p.vapour_pressure, p.atmospheric_pressure))
        """The port's vapour cavity (:class:`models.cavitation.PortCavity`), with cavitation on."""
        if self._cavitating:  # chosen once: without cavitation start and step are the class's
            self.start, self.step = self._start_with_cavity, self._step_with_cavity

    def start(self, t0: float) -> None:
        """Deliver the flow of ``t0`` [s]; the pressure follows from the wave then."""
        self.q_port = -self.params.value(t0)
        self.p_port = port_pressure(self.c_port, self.Zc_port, self.q_port)

    def _start_with_cavity(self, t0: float) -> None:
        """:meth:`start` with the port held at ``p_v`` if the wave would take it below."""
        self.p_port, self.q_port = self._cavity.start(self.c_port, self.Zc_port, -self.params.value(t0))

    def _step_with_cavity(self, t: float, h: float) -> None:
        """:meth:`step` with the port's vapour cavity: the kernel's (:meth:`_impose`), as every model steps."""
        Model.step(self, t, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _impose(self, t: cython.double, h: cython.double) -> cython.void:
        """The flow of ``t``: the port pressure is ``p = c - Zc q`` with ``q = -Q``; with cavitation
        the port's cavity over the step (:meth:`models.cavitation.PortCavity.step`)."""
        q: cython.double = -stepped(t, self._start, self._after, self._before)
        if self._cavitating:
            self.p_port, self.q_port = self._cavity._step(self.c_port, self.Zc_port, q, h)
            self.cavity_volume = self._cavity.volume
            return
        self.q_port = q
        self.p_port = port_pressure(self.c_port, self.Zc_port, self.q_port)
