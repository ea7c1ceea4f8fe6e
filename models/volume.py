"""Lumped volume as a one-step TLM element, a C-type component with ports ``a`` and ``b``.

A volume ``V`` of oil with bulk modulus ``beta`` has the capacitance ``V/beta``
(``dp/dt = beta/V * sum(q_in)``). As a TLM element (DESIGN section 4) it is a lossless line of
one section whose delay is the communication step ``h`` and whose impedance is
``Zc = beta h / V``; its capacitance ``h/Zc = V/beta`` is exact, and its parasitic inertance
``Zc h = beta h^2 / V`` vanishes as ``h^2``. The waves are

    c_a = p_b - Zc q_b,      c_b = p_a - Zc q_a,

evaluated from the Q-type neighbours' ``p``, ``q`` at the same communication point (a declared
feed-through), so the pressure seen at both ports obeys the volume's ODE with one step of
delay. This is exactly :class:`~models.line.Line` with one section and no friction, at the
volume's own ``A L = V``.

With entrained air (``air_fraction > 0``, :mod:`models.oil`) ``beta`` is the effective modulus
at the mean of the port pressures of the last communication point (``initial_pressure`` at the
start), so ``Zc`` follows the pressure one step late; the element's capacitance is then
``V/beta_e(p)``, exact for the pressure held over the step.

A host that steps at a fixed step of its own, other than ``time_step``, gets a volume that fits
itself to it before its first step, as if ``time_step`` were that step (``Zc`` changes from that step
on, noted as a warning); any other step after the first is refused, but a master's shorter last
step (:func:`~models.interface.is_last_step`), which it takes as its own; a step after it is refused.

Replacing each line by a volume holding the line's oil (Appendix D, the "lumped mass line")
is this component with ``volume = pi D^2 L / 4``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cython
from cython.cimports.libc.math import isfinite

from . import constants as k
from .cavitation import atmospheric_pressure_param
from .interface import (Model, Var, c_port, is_last_step, non_finite_inputs, ports, refuse_after_last_step,
                        require_step)
from .line.parameters import LineParameters
from .oil import air_fraction_param, air_law, polytropic_exponent_param
from .parameters import GAUGE_PRESSURE, POSITIVE, Parameters, param

if not cython.compiled:  # compiled: cimported (volume.pxd)
    from .interface import KERNEL_DONE, KERNEL_PYTHON
    from .oil import effective_bulk_modulus

DEFAULT_STEP = LineParameters().natural_step
"""[s] the natural step of the default line (10 in, 4 sections): 57.0 us."""


@dataclass(frozen=True)
class VolumeParameters(Parameters):
    """Parameters of a lumped volume (default: the thesis's valve port volume, 0.5 in^3)."""

    component = "Volume"

    volume: float = param(k.PORT_VOLUME, "m3", "oil volume V", POSITIVE)
    bulk_modulus: float = param(k.BULK_MODULUS, "Pa", "bulk modulus beta of the oil (of the liquid, with air)",
                                POSITIVE)
    time_step: float = param(DEFAULT_STEP, "s", "communication step h of the master (Zc = beta*h/V)", POSITIVE)
    air_fraction: float = air_fraction_param()
    polytropic_exponent: float = polytropic_exponent_param()
    atmospheric_pressure: float = atmospheric_pressure_param()
    initial_pressure: float = param(0.0, "Pa", "with entrained air: the pressure whose stiffness the first step "
                                    "takes (then the ports' mean pressure)", GAUGE_PRESSURE)

    @property
    def impedance(self) -> float:
        """[Pa*s/m^3] ``beta h / V``."""
        return self.bulk_modulus * self.time_step / self.volume

    @property
    def communication_step(self) -> float:
        """[s] the step the volume was set up for."""
        return self.time_step


@cython.cclass
class Volume(Model):
    """Two-port lumped volume (see the module docstring)."""

    Parameters = VolumeParameters
    DESCRIPTION = "Lumped oil volume as a one-step TLM element (C-type TLM ports a and b)"
    INPUTS, OUTPUTS = ports(c_port("a", "port a"), c_port("b", "port b"))
    CALCULATED = (Var("communication_step", "s", "communication step the volume needs (its time_step)"),)
    FEEDTHROUGH = {"a.c": ("b.p", "b.q"), "b.c": ("a.p", "a.q")}

    def __init__(self, params: VolumeParameters):
        """Set the impedance ``Zc = beta h / V`` both ports publish.

        Parameters
        ----------
        params : VolumeParameters
            The volume's parameters, its ``time_step`` the master's step.

        Raises
        ------
        ParameterError
            If a parameter is not positive.
        """
        super().__init__(params)
        self._stepped = False
        self._ended_at = math.nan  # where a master's shorter last step ended (is_last_step), taken as its own
        self._discretise()
        self._why = "its time_step; Zc = beta*h/V depends on it"

    def _discretise(self) -> None:
        """The step and impedance of :attr:`params` (the inputs are not touched)."""
        p = self.params
        self.h = p.time_step
        self._air = air_law(p)
        self._step_per_volume = p.time_step / p.volume  # Zc = beta h/V
        self.Zc_a = self.Zc_b = (p.impedance if self._air is None else
                                 self._air(p.initial_pressure) * self._step_per_volume)
        self._has_air = self._air is not None
        if self._air is not None:
            self._liquid, self._fraction = self._air.liquid, self._air.air_fraction
            self._exponent, self._atmospheric = self._air.exponent, self._air.atmospheric

    def _fit(self, h: float) -> bool:
        """Before its first step, fit the volume to a host's step ``h`` [s], as if
        ``time_step = h`` had been set (``Zc = beta h/V``); note the new ``Zc`` in :attr:`warnings`.

        Returns
        -------
        bool
            Whether it fitted (always, for a step ``0 < h``).
        """
        p = self.params
        fitted, zc = p.replace(time_step=h), self.Zc_a
        if fitted.problems():
            return False
        self.params = fitted
        self._discretise()
        self._why = "the host's first step, to which it fitted Zc = beta*h/V"
        self.warnings.append(f"fitted to the host's step {h:.9g} s before its first step (its own time_step was "
                             f"{p.time_step:.9g} s): the outputs a.Zc, b.Zc = beta*h/V are {self.Zc_a:.6g} Pa.s/m3 "
                             f"from this step on (were {zc:.6g})")
        return True

    @property
    def c_a(self) -> float:
        """[Pa] the wave published at port ``a``: ``p_b - Zc q_b``."""
        self._refresh()
        return self._c_a

    @property
    def c_b(self) -> float:
        """[Pa] the wave published at port ``b``: ``p_a - Zc q_a``."""
        self._refresh()
        return self._c_b

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _refresh(self) -> cython.void:
        """The waves from the other port's inputs of the same instant."""
        self._c_a = self.p_b - self.Zc_b * self.q_b
        self._c_b = self.p_a - self.Zc_a * self.q_a

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """At the volume's own step with finite inputs: with entrained air, the stiffness at this
        communication point's pressure for the next step (the waves follow from the inputs,
        :meth:`_refresh`); anything else is :meth:`_after_kernel`'s."""
        if h != self.h or self._ended_at == self._ended_at or not isfinite(self.p_a + self.q_a + self.p_b + self.q_b):
            return KERNEL_PYTHON
        self._stepped = True
        if self._has_air:
            self.Zc_a = self.Zc_b = effective_bulk_modulus(0.5 * (self.p_a + self.p_b), self._liquid, self._fraction,
                                                           self._exponent, self._atmospheric) * self._step_per_volume
        return KERNEL_DONE

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """A step of another size (within the tolerance, a host's first step it fits itself to, a
        master's shorter last step, taken as its own step, or a rounding leftover: a no-op), or a
        non-finite input (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            If ``h`` is not the volume's step or an input is not finite.
        """
        refuse_after_last_step(t, h, self._ended_at)
        last = self._stepped and is_last_step(t, h, self.h, self.stop_time)
        if not last and not require_step(h, self.h, self._why, "set time_step to the master's step",
                                         None if self._stepped else self._fit):
            return
        if not math.isfinite(self.p_a + self.q_a + self.p_b + self.q_b):
            raise non_finite_inputs(self, t)
        self._stepped = True
        if last:
            self._ended_at = t + h  # not NaN: the kernel leaves every further step to _after_kernel
        if self._air is not None:  # the stiffness at this communication point's pressure, for the next step
            self.Zc_a = self.Zc_b = self._air(0.5 * (self.p_a + self.p_b)) * self._step_per_volume

    def _kernel_variables(self) -> dict[str, int]:
        return {"p_a": cython.cast(cython.Py_ssize_t, cython.address(self.p_a)),
                "q_a": cython.cast(cython.Py_ssize_t, cython.address(self.q_a)),
                "p_b": cython.cast(cython.Py_ssize_t, cython.address(self.p_b)),
                "q_b": cython.cast(cython.Py_ssize_t, cython.address(self.q_b)),
                "c_a": cython.cast(cython.Py_ssize_t, cython.address(self._c_a)),
                "Zc_a": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_a)),
                "c_b": cython.cast(cython.Py_ssize_t, cython.address(self._c_b)),
                "Zc_b": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_b))}
