"""Signal source: constant, step, ramp, sine, and the thesis's trapezoid pulse (Appendix H).

The output ``y(t)`` is, with ``tau = t - start_time``, ``A = amplitude``, ``y0 = offset``:

- ``constant``:  ``y0 + A``
- ``step``:      ``y0`` before ``start_time``, ``y0 + A`` from then on
- ``ramp``:      ``y0 + A * min(tau / rise_time, 1)`` from ``start_time`` (a ramp that holds)
- ``sine``:      ``y0 + A * sin(2 pi f tau + phase)`` from ``start_time``, ``y0`` before
- ``trapezoid``: ``y0 + A *`` (``tau/rise_time`` while rising, 1 for ``hold_time``, then down
  to 0 over ``fall_time``), ``y0`` outside the pulse. Appendix H's pulse is ``A = 10 mA`` with
  2 ms rise, 2 ms hold and 2 ms fall, starting at 0 (``current := scur*time/0.002``, ...,
  ``3*scur*(1-time/0.006)``).

The source has no unit of its own: ``amplitude``, ``offset`` and ``y`` are in the SI unit of the
input it drives (A for a valve current, m/s for a velocity reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cython
from cython.cimports.libc.math import isfinite, sin

from . import constants as k
from .interface import Model, Var, non_finite_outputs
from .parameters import FINITE, NONNEGATIVE, Parameters, Problem, one_of, param

if not cython.compiled:  # compiled: cimported (signal.pxd)
    from .interface import KERNEL_CHECK, KERNEL_DONE

KINDS = ("constant", "step", "ramp", "sine", "trapezoid")
_TWO_PI = 2 * math.pi  # a C double compiled (signal.pxd)


@dataclass(frozen=True)
class SignalSourceParameters(Parameters):
    """Parameters of a signal source (default: the thesis's 5 mA current step at t = 0)."""

    component = "SignalSource"

    kind: str = param("step", "", "waveform: " + ", ".join(KINDS), one_of(*KINDS))
    amplitude: float = param(5 * k.MILLIAMPERE, "1", "[M] amplitude A, in the SI unit of the driven input", FINITE)
    offset: float = param(0.0, "1", "[M] offset y0 added to the waveform, in the SI unit of the driven input", FINITE)
    start_time: float = param(0.0, "s", "time at which the waveform starts", FINITE)
    rise_time: float = param(2e-3, "s", "rise time of ramp and trapezoid", NONNEGATIVE)
    hold_time: float = param(2e-3, "s", "time the trapezoid holds its amplitude", NONNEGATIVE)
    fall_time: float = param(2e-3, "s", "fall time of the trapezoid", NONNEGATIVE)
    frequency: float = param(10.0, "Hz", "frequency of the sine", NONNEGATIVE)
    phase: float = param(0.0, "rad", "phase of the sine at start_time", FINITE)

    def value(self, t: float) -> float:
        """The signal's value (the formulas of the module docstring).

        Parameters
        ----------
        t : float
            [s] the time, compared with ``start_time``.

        Returns
        -------
        float
            ``y(t)``, in the SI unit of the input it drives.
        """
        return float(waveform(KINDS.index(self.kind), t, self.start_time, self.amplitude, self.offset,
                              self.rise_time, self.hold_time, self.fall_time, self.frequency, self.phase))

    def _cross_checks(self) -> list[Problem]:
        if self.kind == "trapezoid" and self.rise_time + self.hold_time + self.fall_time == 0:
            return [Problem("hold_time", self.hold_time, "s", "a trapezoid needs rise_time + hold_time + fall_time > 0")]
        return []


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _waveform(kind: cython.int, t: cython.double, start: cython.double, a: cython.double, y0: cython.double,
              rise: cython.double, hold: cython.double, fall: cython.double, frequency: cython.double,
              phase: cython.double) -> cython.double:
    """The formulas of the module docstring; ``kind`` is the index in :data:`KINDS`."""
    tau: cython.double = t - start
    if kind == 0:  # constant
        return y0 + a
    if tau < 0:
        return y0
    if kind == 1:  # step
        return y0 + a
    if kind == 2:  # ramp
        return y0 + (a * tau / rise if tau < rise else a)
    if kind == 3:  # sine
        return y0 + a * sin(_TWO_PI * frequency * tau + phase)
    # trapezoid
    if tau < rise:
        return y0 + a * tau / rise
    tau -= rise
    if tau < hold:
        return y0 + a
    tau -= hold
    if tau < fall:
        return y0 + a * (1.0 - tau / fall)
    return y0


def waveform(kind: int, t: float, start: float, a: float, y0: float, rise: float, hold: float, fall: float,
             frequency: float, phase: float) -> float:
    """:meth:`SignalSourceParameters.value` with the parameters as numbers (``kind`` the index in
    :data:`KINDS`); compiled, the kernel's own function."""
    return _waveform(kind, t, start, a, y0, rise, hold, fall, frequency, phase)


@cython.cclass
class SignalSource(Model):
    """Signal source (see the module docstring)."""

    Parameters = SignalSourceParameters
    DESCRIPTION = "Signal source: constant, step, ramp, sine or the thesis's trapezoid pulse"
    OUTPUTS = (Var("y", "1", "[M] the signal, in the SI unit of the input it drives"),)

    def __init__(self, params: SignalSourceParameters):
        super().__init__(params)
        p = self.params
        self._kind = KINDS.index(p.kind)
        self._shape = (p.start_time, p.amplitude, p.offset, p.rise_time, p.hold_time, p.fall_time, p.frequency,
                       p.phase)
        self.y = 0.0

    def start(self, t0: float) -> None:
        """Output the signal at ``t0`` [s]."""
        self.y = self.params.value(t0)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Output the signal at the end of the step, ``t + h`` (any step: the signal is
        evaluated, not integrated); a value that is not finite is :meth:`_after_kernel`'s."""
        s = self._shape
        self.y = _waveform(self._kind, t + h, s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7])
        return KERNEL_DONE if isfinite(self.y) else KERNEL_CHECK

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """The value is not finite: raise :class:`~models.interface.StepError`."""
        raise non_finite_outputs(self, t, h)

    def _kernel_variables(self) -> dict[str, int]:
        return {"y": cython.cast(cython.Py_ssize_t, cython.address(self.y))}
