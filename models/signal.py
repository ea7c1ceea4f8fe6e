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

from . import constants as k
from .interface import Model, Var, non_finite_outputs
from .parameters import FINITE, NONNEGATIVE, Parameters, Problem, one_of, param

KINDS = ("constant", "step", "ramp", "sine", "trapezoid")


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
        tau = t - self.start_time
        a, y0, kind = self.amplitude, self.offset, self.kind
        if kind == "constant":
            return y0 + a
        if tau < 0:
            return y0
        if kind == "step":
            return y0 + a
        if kind == "ramp":
            return y0 + (a * tau / self.rise_time if tau < self.rise_time else a)
        if kind == "sine":
            return y0 + a * math.sin(2 * math.pi * self.frequency * tau + self.phase)
        # trapezoid
        if tau < self.rise_time:
            return y0 + a * tau / self.rise_time
        tau -= self.rise_time
        if tau < self.hold_time:
            return y0 + a
        tau -= self.hold_time
        if tau < self.fall_time:
            return y0 + a * (1.0 - tau / self.fall_time)
        return y0

    def _cross_checks(self) -> list[Problem]:
        if self.kind == "trapezoid" and self.rise_time + self.hold_time + self.fall_time == 0:
            return [Problem("hold_time", self.hold_time, "s", "a trapezoid needs rise_time + hold_time + fall_time > 0")]
        return []


class SignalSource(Model):
    """Signal source (see the module docstring)."""

    Parameters = SignalSourceParameters
    DESCRIPTION = "Signal source: constant, step, ramp, sine or the thesis's trapezoid pulse"
    OUTPUTS = (Var("y", "1", "[M] the signal, in the SI unit of the input it drives"),)

    def start(self, t0: float) -> None:
        """Output the signal at ``t0`` [s]."""
        self.y = self.params.value(t0)

    def step(self, t: float, h: float) -> None:
        """Output the signal at the end of the step.

        Parameters
        ----------
        t : float
            [s] the step's start.
        h : float
            [s] the step (any length: the signal is evaluated, not integrated).

        Raises
        ------
        StepError
            If the value is not finite.
        """
        self.y = self.params.value(t + h)
        if not math.isfinite(self.y):
            raise non_finite_outputs(self, t, h)
