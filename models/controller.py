"""Sampled controllers: the thesis's PID (eq 79-85) and variable-structure controller (eq 86-88).

Both are physics-free. They read a ``reference`` r and a ``measurement`` c (piston velocity or
position, chosen by the scenario's connections) and drive the valve ``current``. Common to both:

- **sampling**: samples at ``t_k = k * sample_time`` from the start; a sample due in a step
  ``[t, t + h)`` uses the inputs held at ``t``, and the output is held between samples (zero-order
  hold). Differences of the measurement are divided by the time between the measurements
  actually used (the communication points), which is the sample time when it is a multiple of
  the master's step; otherwise it alternates (0.1 ms samples of 57 us steps use measurements
  57 or 114 us apart), and dividing by the sample time, as the thesis's formulas do, would
  make the derivatives 0.57 and 1.14 times the true one in turn. The output of a sample
  reaches the valve at the next communication point, so the loop has the co-simulation's
  one-step delay (one master step, 57 us with 10-inch lines) on top of the sample hold; the
  thesis's programs had the same (``PID`` before ``rk4``).
- **saturation** at +-``saturation`` (the thesis's simulation clamps at the rated 20 mA,
  Appendix M; the rig used +-10 mA, Chapter V), then the ``offset`` current is added (the rig's
  null offset, Appendix R: ``setvolt := -(current + Offset)/4``).
- **measurement noise**: Gaussian, standard deviation ``noise_std``, drawn once per sample from a
  generator seeded with ``noise_seed``; two runs with one seed are identical.

Units: ``reference``, ``measurement`` and every parameter whose description starts with
``[...M...]`` are in SI units of the measured variable M (m/s for velocity, m for position):
the description gives the unit with M standing for the measurement's unit (a proportional gain
is ``[A/M]``, i.e. A/(m/s) in a velocity loop). An FMI host that does not know the convention
sets them in SI; this project's orchestrator converts ``"12.98 mA/(in/s)"`` to them.

**PID.** Gains are the continuous ones of eq 79, ``Kp`` [A/M], ``Ki = Kp/Ti`` [A/(M s)] and
``Kd = Kp Td`` [A s/M], as Ziegler and Nichols' Table I gives them; with the sample time T the
discrete gains of eq 84 are ``ki = Ki T`` and ``kd = Kd / T``. The thesis quotes discrete gains
(Appendix L: ``Kp = 12.98, Ki = 0.44, Kd = 39.6`` at T = 0.1 ms, in mA and in/s); in this
model's units those are ``Ki = 0.44/T``, ``Kd = 39.6 T``.

- ``form: incremental`` is eq 85, ``dm = Kp (c[n-1] - c[n]) + ki (r[n] - c[n]) + kd (2 c[n-1] -
  c[n-2] - c[n])``, added to the saturated previous output (Appendix M: ``Ms := current``), so it
  never winds up.
- ``form: positional`` is the same law summed, ``m[n] = Kp (c[0] - c[n]) + ki sum(r[k] - c[k]) +
  kd (c[n-1] - c[n])``, with the integral frozen while the output saturates (conditional
  integration). While neither saturates the two forms give the same output.
- ``proportional_on: measurement`` (the default) is eq 83-85: P and D act on the measurement,
  so a change of the reference moves the output only through the integral term, and a P-only
  controller ignores the reference. The thesis derives eq 83 from eq 81 by substituting
  ``e = r - c`` but drops the reference's increments ``r[n] - r[n-1]``: the two agree only for
  a constant reference (Appendix M's ``Rn``), not for a ramp. ``proportional_on: error`` is eq 81
  itself, P and D on ``e`` (with no error before the start, so a reference step kicks them).

Before the first sample the past is the first measurement held (no kick) or, on the error, zero.

**VSS.** Error states ``x1 = r - c``, ``x2 = (x1[n] - x1[n-1]) / T``, ``x3 = (x2[n] - x2[n-1]) / T``
(Appendices P and R; T the time between the measurements, see above), sliding plane
``sigma = c1 x1 + x2`` (``order: 2``) or ``c1 x1 + c2 x2 + x3`` (``order: 3``), eq 87 with
``c_n = 1``, and eq 88's control

    u = psi1 x1 + psi2 x2 + delta0 sgn(sigma),   psi_i = alpha_i if x_i sigma > 0 else beta_i.

The thesis's velocity law (eq 117-120) puts a switching gain on x2 = x_n, outside eq 88's
``k <= n - 1``; the model allows it (set ``alpha2 = beta2 = 0`` to leave it out). Writing
``psi_i x_i = m_i x_i + d_i |x_i| sgn(sigma)`` with ``m_i = (alpha_i + beta_i)/2`` and
``d_i = (alpha_i - beta_i)/2`` shows where the discontinuity is; a ``boundary_layer`` Phi > 0
replaces ``sgn(sigma)`` there by ``sat(sigma / (c1 Phi))`` (Phi in units of M, as sigma/c1),
the standard cure for chattering (Slotine and Li 1991, section 7.2), which the thesis did not
have. With Phi = 0 the law is the thesis's pure switching; at sigma = 0 exactly, sgn is 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import cython
import numpy as np
from cython.cimports.libc.math import fabs, isfinite

from . import constants as k
from .interface import Model, StepError, Var, non_finite_outputs
from .parameters import FINITE, NONNEGATIVE, POSITIVE, Parameters, Problem, Rule, one_of, param

if not cython.compiled:  # compiled: cimported (controller.pxd)
    from .interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON

FORMS = ("incremental", "positional")
ACTIONS = ("measurement", "error")
ORDERS = (2, 3)

SAMPLE_TOLERANCE = 1e-9
"""A sample instant within this fraction of the sample time after a step's end still belongs to
the next step (round-off in ``k * T`` against the master's ``t``)."""
_TOLERANCE = SAMPLE_TOLERANCE  # the same, a C double compiled (controller.pxd)

_SEED = Rule(lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0, "must be a whole number >= 0")


@dataclass(frozen=True)
class ControllerParameters(Parameters):
    """What every sampled controller has: sampling, saturation, offset, measurement noise."""

    sample_time: float = param(1e-4, "s", "controller period T (the thesis's simulation 0.1 ms, the rig 26 ms)",
                               POSITIVE)
    saturation: float = param(20 * k.MILLIAMPERE, "A", "the output is clamped to +-saturation before the offset is "
                              "added (rated current 20 mA; the rig used 10 mA)", POSITIVE)
    offset: float = param(0.0, "A", "current added to the clamped output (the rig's null offset)", FINITE)
    noise_std: float = param(0.0, "1", "[M] standard deviation of Gaussian noise added to the measurement",
                             NONNEGATIVE)
    noise_seed: int = param(0, "", "seed of the measurement noise", _SEED)


@cython.cclass
class SampledController(Model):
    """Sampling, hold, saturation, offset and noise; subclasses implement ``law(r, c)``."""

    INPUTS = (
        Var("reference", "1", "[M] reference r (the setpoint), in the SI unit of the measurement"),
        Var("measurement", "1", "[M] measured variable c (piston velocity or position), SI"),
    )
    OUTPUTS = (
        Var("current", "A", "valve current: the clamped control plus the offset"),
        Var("error", "1", "[M] control error r - c at the last sample (noise included)"),
    )

    def start(self, t0: float) -> None:
        """Put the first sample at ``t0``, the output at the offset, and clear the law's memory.

        Parameters
        ----------
        t0 : float
            [s] the start time, the first sample instant.
        """
        p = self.params
        self._t0 = t0
        self._next = 0  # index of the next sample instant t0 + k T
        self._rng = np.random.default_rng(p.noise_seed) if p.noise_std > 0 else None
        self._noisy, self._noise_std = p.noise_std > 0, p.noise_std
        self._T, self._offset, self._saturation = p.sample_time, p.offset, p.saturation
        self._first = True
        self.control = 0.0  # the clamped control, without the offset
        self.current = p.offset
        self.error = 0.0
        self.reset()

    def reset(self) -> None:
        """Clear the law's memory (called by ``start``)."""

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Take every sample due within ``[t, t + h)`` from the inputs held at ``t`` (any step: it
        may hold no sample or several). A non-finite input of a sample is :meth:`_after_kernel`'s
        (nothing sampled then), as is a non-finite output; noise takes Python (the GIL)."""
        T: cython.double = self._T
        end: cython.double = t + h
        while self._t0 + self._next * T < end - _TOLERANCE * T:
            if not (isfinite(self.reference) and isfinite(self.measurement)):
                return KERNEL_PYTHON
            self._sample(t)
            self._next += 1
        self.current = self.control + self._offset
        return KERNEL_DONE if isfinite(self.current) else KERNEL_CHECK

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """A sample's non-finite input, or a non-finite output (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            Always: which input or output, and its value.
        """
        if code == KERNEL_CHECK:
            raise non_finite_outputs(self, t, h)
        r, c = self.reference, self.measurement
        raise StepError(f"non-finite input at t = {t:.9g} s: reference = {r!r}, measurement = {c!r}")

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _sample(self, t: cython.double) -> cython.void:
        """One sample with the inputs held since ``t`` (when the measurement was taken)."""
        r: cython.double = self.reference
        c: cython.double = self.measurement
        if self._noisy:
            with cython.gil:
                c = c + self._noise_std * float(self._rng.standard_normal())
        self.error = r - c
        if self._first:
            self._tau = t - self._T  # as if sampled one period before
        dt: cython.double = t - self._tau
        self._tau = t
        self.control = self._law(r, c, dt)
        self._first = False

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _clamp(self, u: cython.double) -> cython.double:
        s: cython.double = self._saturation
        return s if u > s else -s if u < -s else u

    def clamp(self, u: float) -> float:
        """Saturate a control.

        Parameters
        ----------
        u : float
            [A] the control the law computed, before it is saturated.

        Returns
        -------
        float
            [A] ``u`` clipped to ``+-saturation``.
        """
        return self._clamp(u)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _law(self, r: cython.double, c: cython.double, dt: cython.double) -> cython.double:
        """:meth:`law`, compiled (the subclasses')."""
        return 0.0

    def _kernel_variables(self) -> dict[str, int]:
        return {"reference": cython.cast(cython.Py_ssize_t, cython.address(self.reference)),
                "measurement": cython.cast(cython.Py_ssize_t, cython.address(self.measurement)),
                "current": cython.cast(cython.Py_ssize_t, cython.address(self.current)),
                "error": cython.cast(cython.Py_ssize_t, cython.address(self.error))}

    def law(self, r: float, c: float, dt: float) -> float:
        """The control law of one sample.

        Parameters
        ----------
        r : float
            [M] the reference.
        c : float
            [M] the measurement, noise included.
        dt : float
            [s] the time since the previous sample's measurement (0 if both came from one
            communication point).

        Returns
        -------
        float
            [A] the clamped control, without the offset.
        """
        return self._law(r, c, dt)


@dataclass(frozen=True)
class PIDControllerParameters(ControllerParameters):
    """Gains of the thesis's discrete PID (continuous gains; see the module docstring)."""

    component = "PIDController"

    Kp: float = param(0.0, "1", "[A/M] proportional gain Kp", FINITE)
    Ki: float = param(0.0, "1", "[A/(M*s)] integral gain Ki = Kp/Ti (discrete ki = Ki T, eq 84)", FINITE)
    Kd: float = param(0.0, "1", "[A*s/M] derivative gain Kd = Kp Td (discrete kd = Kd/T, eq 84)", FINITE)
    form: str = param("incremental", "", "incremental (eq 85, the thesis's) or positional (eq 80 summed)",
                      one_of(*FORMS))
    proportional_on: str = param("measurement", "", "P and D act on the measurement (eq 83-85, the thesis's) or "
                                 "on the error (eq 81)", one_of(*ACTIONS))


@cython.cclass
class PIDController(SampledController):
    """The thesis's discrete PID, incremental (eq 85) or positional (see the module docstring)."""

    Parameters = PIDControllerParameters
    DESCRIPTION = "Discrete PID controller (thesis eq 79-85), incremental or positional, sampled, saturated"

    def reset(self) -> None:
        """Clear the past measurements, derivative and integral."""
        self._s1 = self._s0 = self._d1 = 0.0
        self._integral = 0.0
        p = self.params
        self._Kp, self._Ki, self._Kd = p.Kp, p.Ki, p.Kd
        self._incremental, self._on_measurement = p.form == "incremental", p.proportional_on == "measurement"

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _law(self, r: cython.double, c: cython.double, dt: cython.double) -> cython.double:
        """Eq 85 (incremental) or its sum (positional), see :meth:`SampledController.law`."""
        e: cython.double = r - c
        s: cython.double = -c if self._on_measurement else e  # what P and D act on
        if self._first:  # the past: the first measurement held (no kick), or no error before the start
            self._s0 = self._s1 = s if self._on_measurement else 0.0
        d: cython.double = (s - self._s1) / dt if dt > 0 else self._d1  # kd (s - 2 s1 + s2) = Kd (d - d1)
        u: cython.double
        if self._incremental:
            dm: cython.double = self._Kp * (s - self._s1) + self._Ki * self._T * e + self._Kd * (d - self._d1)
            u = self._clamp(self.control + dm)
        else:
            integral: cython.double = self._integral + e
            raw: cython.double = self._Kp * (s - self._s0) + self._Ki * self._T * integral + self._Kd * d
            u = self._clamp(raw)
            if u == raw:
                self._integral = integral
        self._s1, self._d1 = s, d
        return u


@dataclass(frozen=True)
class VSSControllerParameters(ControllerParameters):
    """Sliding plane and switching gains of the thesis's VSS (eq 86-88)."""

    component = "VSSController"

    order: int = param(2, "", "number n of error states x1..xn (2 or 3): sigma = c1 x1 + x2, or c1 x1 + c2 x2 + x3",
                       Rule(lambda v: v in ORDERS, "must be 2 or 3"))
    c1: float = param(10.0, "1", "sliding-plane coefficient of x1, SI (1/s for order 2, 1/s2 for order 3)",
                      POSITIVE)
    c2: float = param(0.0, "1", "sliding-plane coefficient of x2 for order 3, SI (1/s)", NONNEGATIVE)
    alpha1: float = param(0.0, "1", "[A/M] switching gain psi1 where x1 sigma > 0", FINITE)
    beta1: float = param(0.0, "1", "[A/M] switching gain psi1 where x1 sigma < 0", FINITE)
    alpha2: float = param(0.0, "1", "[A*s/M] switching gain psi2 where x2 sigma > 0", FINITE)
    beta2: float = param(0.0, "1", "[A*s/M] switching gain psi2 where x2 sigma < 0", FINITE)
    delta0: float = param(0.0, "A", "gain of the delta0 sgn(sigma) term", NONNEGATIVE)
    boundary_layer: float = param(0.0, "1", "[M] width Phi of the boundary layer on sigma/c1 (0: pure switching)",
                                  NONNEGATIVE)

    def _cross_checks(self) -> list[Problem]:
        if self.order == 3 and self.c2 <= 0:
            return [Problem("c2", self.c2, "1", "an order-3 sliding plane c1 x1 + c2 x2 + x3 needs c2 > 0")]
        return []


@cython.cclass
class VSSController(SampledController):
    """The thesis's variable-structure controller (see the module docstring)."""

    Parameters = VSSControllerParameters
    DESCRIPTION = "Variable-structure (sliding-mode) controller (thesis eq 86-88), optional boundary layer"
    OUTPUTS = SampledController.OUTPUTS + (
        Var("x2", "1", "[M/s] error derivative x2 = dx1/dt (finite difference) at the last sample"),
        Var("x3", "1", "[M/s^2] second error derivative x3 (order 3) at the last sample"),
        Var("sigma", "1", "[M] sliding variable sigma divided by c1 (0 on the sliding plane)"),
    )

    def reset(self) -> None:
        """Clear the error states and their derivatives."""
        self._x1 = self._x2 = 0.0
        self._dt = self.params.sample_time
        self.x2 = self.x3 = self.sigma = 0.0
        p = self.params
        self._order, self._c1, self._c2, self._delta0, self._layer = p.order, p.c1, p.c2, p.delta0, p.boundary_layer
        self._alpha1, self._beta1, self._alpha2, self._beta2 = p.alpha1, p.beta1, p.alpha2, p.beta2

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _law(self, r: cython.double, c: cython.double, dt: cython.double) -> cython.double:
        """Eq 86-88 with the optional boundary layer, see :meth:`SampledController.law`."""
        x1: cython.double = r - c
        x2: cython.double
        x3: cython.double
        if self._first:  # no past yet: derivatives start at 0 (Appendix R: X2 := 0; X3 := 0)
            x2 = x3 = 0.0
        elif dt > 0:  # backward differences over the time between the measurements
            x2 = (x1 - self._x1) / dt
            x3 = (x2 - self._x2) / (0.5 * (dt + self._dt))
            self._dt = dt
        else:  # a second sample from the same communication point: nothing new
            x2, x3 = self._x2, self.x3
        self._x1, self._x2 = x1, x2
        sigma: cython.double = self._c1 * x1 + (x2 if self._order == 2 else self._c2 * x2 + x3)
        self.x2, self.x3, self.sigma = x2, (x3 if self._order == 3 else 0.0), sigma / self._c1
        s: cython.double
        if self._layer > 0:  # max(-1, min(1, sigma/Phi))
            s = self.sigma / self._layer
            s = s if s < 1.0 else 1.0  # min(1.0, s), as Python's for a NaN too
            s = s if s > -1.0 else -1.0
        else:
            s = 1.0 if sigma > 0 else -1.0 if sigma < 0 else 0.0
        mean: cython.double = 0.5 * ((self._alpha1 + self._beta1) * x1 + (self._alpha2 + self._beta2) * x2)
        half: cython.double = 0.5 * ((self._alpha1 - self._beta1) * fabs(x1) + (self._alpha2 - self._beta2) * fabs(x2))
        return self._clamp(mean + (half + self._delta0) * s)

    def _kernel_variables(self) -> dict[str, int]:
        variables = SampledController._kernel_variables(self)
        variables.update({"x2": cython.cast(cython.Py_ssize_t, cython.address(self.x2)),
                          "x3": cython.cast(cython.Py_ssize_t, cython.address(self.x3)),
                          "sigma": cython.cast(cython.Py_ssize_t, cython.address(self.sigma))})
        return variables
