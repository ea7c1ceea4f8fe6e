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

from . import constants as k
from .cavitation import (PortCavity, atmospheric_pressure_param, cavitation_param, vapour_pressure_gauge,
                         vapour_pressure_param)
from .interface import (VACUUM, Model, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from .parameters import FINITE, GAUGE_PRESSURE, Parameters, param
from .waves import port_flow, port_pressure


def _check_port(model: Model, t: float) -> tuple[float, float]:
    """The port's ``c``, ``Zc``, checked finite and connected (StepError otherwise)."""
    c, z = model.c_port, model.Zc_port
    if not math.isfinite(c + z):
        raise non_finite_inputs(model, t)
    if not z > 0:
        require_connected(t, port=z)
    return c, z


def _check_result(model: Model, t: float, h: float) -> None:
    """StepError for a non-finite output; a warning for a pressure below vacuum."""
    if not math.isfinite(model.p_port + model.q_port):
        raise non_finite_outputs(model, t, h)
    if model.p_port < VACUUM:
        note_vacuum(model, t + h)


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
        return self.pressure if t >= self.start_time else self.initial_pressure


class PressureSource(Model):
    """Ideal pressure source (see the module docstring)."""

    Parameters = PressureSourceParameters
    DESCRIPTION = "Ideal pressure source (Q-type TLM port 'port')"
    INPUTS, OUTPUTS = ports(q_port("port", "the source"))

    def start(self, t0: float) -> None:
        """Impose the pressure of ``t0`` [s]; the flow follows from the wave then."""
        self.p_port = self.params.value(t0)
        self.q_port = port_flow(self.c_port, self.p_port, self.Zc_port)

    def step(self, t: float, h: float) -> None:
        """Impose the pressure of ``t + h``; the flow follows from the new wave.

        Parameters
        ----------
        t : float
            [s] the step's start.
        h : float
            [s] the step, any length.

        Raises
        ------
        StepError
            If the wave or impedance is not finite, no C-type component is connected, or the
            flow overflows.
        """
        c, z = _check_port(self, t)
        self.p_port = self.params.value(t + h)
        self.q_port = port_flow(c, self.p_port, z)
        _check_result(self, t, h)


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
        return self.flow if t >= self.start_time else self.initial_flow


class FlowSource(Model):
    """Ideal flow source; with zero flow a blocked end (see the module docstring)."""

    Parameters = FlowSourceParameters
    DESCRIPTION = "Ideal flow source, a blocked end at zero flow (Q-type TLM port 'port')"
    INPUTS, OUTPUTS = ports(q_port("port", "the source"))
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
        p = self.params
        if p.cavitation != "none":  # chosen once: without cavitation start and step are the class's
            self._cavity = PortCavity(vapour_pressure_gauge(p.vapour_pressure, p.atmospheric_pressure))
            self.start, self.step = self._start_with_cavity, self._step_with_cavity

    def start(self, t0: float) -> None:
        """Deliver the flow of ``t0`` [s]; the pressure follows from the wave then."""
        self.q_port = -self.params.value(t0)
        self.p_port = port_pressure(self.c_port, self.Zc_port, self.q_port)

    def step(self, t: float, h: float) -> None:
        """Deliver the flow of ``t + h``: the port pressure is ``p = c - Zc q`` with ``q = -Q``.

        Parameters
        ----------
        t : float
            [s] when the step starts.
        h : float
            [s] its length, any.

        Raises
        ------
        StepError
            If an input is not finite, nothing is connected, or the pressure overflows.
        """
        c, z = _check_port(self, t)
        self.q_port = -self.params.value(t + h)
        self.p_port = port_pressure(c, z, self.q_port)
        _check_result(self, t, h)

    def _start_with_cavity(self, t0: float) -> None:
        """:meth:`start` with the port held at ``p_v`` if the wave would take it below."""
        self.p_port, self.q_port = self._cavity.start(self.c_port, self.Zc_port, -self.params.value(t0))

    def _step_with_cavity(self, t: float, h: float) -> None:
        """:meth:`step` with the port's vapour cavity (:meth:`models.cavitation.PortCavity.step`)."""
        c, z = _check_port(self, t)
        self.p_port, self.q_port = self._cavity.step(c, z, -self.params.value(t + h), h)
        self.cavity_volume = self._cavity.volume
        _check_result(self, t, h)
