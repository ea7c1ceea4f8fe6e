"""Double-rod cylinder with Coulomb or Stribeck friction, stiction, end stops and leakage; Q-type ports A, B.

State: piston position ``x`` (from mid-stroke, positive towards chamber B), velocity ``v``,
chamber pressures ``p_A``, ``p_B``. With the flows ``q_X = (c_X - p_X)/Zc_X`` arriving from the
connected lines (DESIGN section 2) and the chamber volumes ``V_A = V_A0 + A_p x``,
``V_B = V_B0 - A_p x`` (``V_X0``: oil in the chamber at mid-stroke):

    dp_A/dt = beta/V_A * (q_A - A_p v - C_i (p_A - p_B) - C_e p_A)       (eq 55, 65)
    dp_B/dt = beta/V_B * (q_B + A_p v + C_i (p_A - p_B) - C_e p_B)       (eq 56, 66)
    m dv/dt = A_p (p_A - p_B) + F_ext + F_friction                        (eq 57, 63, 68)

``C_i``, ``C_e``: internal (A to B) and external leakage coefficients. With entrained air
(``air_fraction > 0``) ``beta`` is the effective modulus at each chamber's pressure
(:mod:`models.oil`). Friction (eq 58,
``Ff = fc * m * g``): while sliding, ``F_friction = -sign(v) F_c - b v``, or with a Stribeck
velocity ``v_s > 0`` the Stribeck curve ``-sign(v) [F_c + (F_s - F_c) exp(-(|v|/v_s)^delta)] - b v``
(Armstrong-Helouvry, Dupont and Canudas de Wit 1994, Automatica 30(7)); at rest the piston
sticks while the driving force ``|A_p (p_A - p_B) + F_ext| <= F_s = stiction_ratio * F_c``
and breaks away when it exceeds it. At an end stop (``|x| = stroke/2``) the piston stops
dead (an inelastic stop) and stays until the driving force pulls it away by more than ``F_s``.
The friction law is an object the cylinder holds (:mod:`models.cylinder.friction`); the modes,
the stops and the event location are the cylinder's, whatever the law.

Within a step the arriving waves are interpolated linearly between the values received at the
previous and at this communication point (see :mod:`models.interface`).

The mode changes are located exactly within a step: velocity reversal, arrival at a stop and
break-away are events of the RK4 substep, found by regula falsi on the substep length, and the
integration restarts from the event in the new mode. The friction force is therefore never
integrated across its discontinuity.

Where the thesis is wrong (DESIGN section 6): some of its programs apply ``-Ff`` even at rest,
which drives a resting piston backwards; and its chamber volumes ``(Va/2 - 0.5) + X*Ap``, with
``X`` from 0 to 10 in, go negative after about 1.8 in. Here friction opposes motion and holds a
resting piston, ``x`` is measured from mid-stroke and the parameters are checked so that both
chambers keep oil at both ends of the stroke.
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import isfinite

from ..cavitation import cavity_pressure
from ..interface import (Model, StepError, Var, non_finite_inputs, non_finite_outputs, note_vacuum, ports, q_port,
                        require_connected)
from ..numerics import substeps
from ..oil import air_law
from ..waves import ArrivingWave
from .friction import piston_friction
from .parameters import CylinderParameters
from .piston import PistonDynamics

# What the kernel found that Python reports (_after_kernel), the faults of a step: NON_FINITE_INPUT,
# UNCONNECTED, TOO_STIFF, NON_FINITE_STATE (compiled: the enum of model.pxd).
if not cython.compiled:  # compiled: cimported (model.pxd)
    from ..cavitation import lumped_cavity
    from ..interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON
    State = tuple
    NON_FINITE_INPUT, UNCONNECTED, TOO_STIFF, NON_FINITE_STATE = 1, 2, 3, 4


@cython.cclass
class Cylinder(Model):
    """Double-rod cylinder (see the module docstring)."""

    Parameters = CylinderParameters
    DESCRIPTION = ("Double-rod cylinder with Coulomb or Stribeck friction, stiction, end stops and leakage "
                   "(Q-type ports A, B)")
    INPUTS, OUTPUTS = ports(q_port("A", "chamber A"), q_port("B", "chamber B"))
    INPUTS = INPUTS + (Var("F_ext", "N", "external force on the piston, positive towards chamber B (+x)"),)
    OUTPUTS = OUTPUTS + (
        Var("x", "m", "piston position from mid-stroke, positive towards chamber B"),
        Var("v", "m/s", "piston velocity"),
        Var("F_friction", "N", "friction force on the piston (static friction while stuck)"),
        Var("cavity_volume_A", "m3", "volume of the vapour cavity in chamber A (cavitation 'dvcm'; else 0)"),
        Var("cavity_volume_B", "m3", "volume of the vapour cavity in chamber B (cavitation 'dvcm'; else 0)"),
    )

    def __init__(self, params: CylinderParameters):
        """Set the piston at rest (stuck) at its initial position and pressures.

        Parameters
        ----------
        params : CylinderParameters
            The cylinder's and load's parameters.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule, e.g. a chamber that would empty within the stroke.
        """
        super().__init__(params)
        p = self.params
        self.x = float(p.initial_position)
        self.v = 0.0
        self.p_A = float(p.initial_pressure_A)
        self.p_B = float(p.initial_pressure_B)
        self.q_A = self.q_B = 0.0
        self.F_friction = 0.0
        self.stuck = True
        self.direction = 0.0
        self.x_max = p.stroke / 2
        self.x_min = -self.x_max
        self._wave_A, self._wave_B = ArrivingWave(), ArrivingWave()
        self.friction = piston_friction(p)
        """The friction law of the piston (:mod:`models.cylinder.friction`)."""
        self._air = air_law(p)
        """The oil's bulk modulus law with entrained air, or ``None`` (constant ``bulk_modulus``)."""
        self._floor = cavity_pressure(p)
        """[Pa] the chambers' vapour pressure (gauge) with cavitation on, else ``None``."""
        self._has_floor = self._floor is not None
        self._cavity_stiffness = 0.0
        if self._floor is not None:  # the oil's modulus in a cavitating chamber, for its cavity's volume
            self._cavity_stiffness = p.bulk_modulus if self._air is None else self._air(self._floor)
        self._piston = PistonDynamics(p, self.friction, self._air, self._floor)
        """The equations of a step and their integration (:mod:`models.cylinder.piston`)."""
        self._s_A, self._s_B = self.p_A, self.p_B  # the liquid states: the pressures while no cavity is open
        self.cavity_volume_A = self.cavity_volume_B = 0.0
        self._fault = 0

    def start(self, t0: float) -> None:
        """Port flows from the waves at ``t0`` and the initial chamber pressures.

        Parameters
        ----------
        t0 : float
            [s] the start time, whose waves ``c_A``, ``c_B`` the master has set.
        """
        self.q_A = self._wave_A.start(self.c_A, self.Zc_A, self.p_A)
        self.q_B = self._wave_B.start(self.c_B, self.Zc_B, self.p_B)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """Integrate piston and chambers from ``t`` to ``t + h`` (any ``h > 0``: the RK4
        substeps follow the stiffness), locating every mode change (:mod:`models.cylinder.piston`).
        What it cannot take (a non-finite input, a port with no C-type component connected,
        dynamics too fast for the step, a non-finite state) it leaves in ``_fault`` for
        :meth:`_after_kernel`; a non-finite output or a chamber below vacuum it flags."""
        cA: cython.double = self.c_A
        zA: cython.double = self.Zc_A
        cB: cython.double = self.c_B
        zB: cython.double = self.Zc_B
        F_ext: cython.double = self.F_ext
        if not isfinite(cA + zA + cB + zB + F_ext):
            self._fault = NON_FINITE_INPUT
            return KERNEL_PYTHON
        if not (zA > 0 and zB > 0):
            self._fault = UNCONNECTED
            return KERNEL_PYTHON
        ca0, dca, iza = self._wave_A._over_step(cA, zA, h)
        cb0, dcb, izb = self._wave_B._over_step(cB, zB, h)
        self._piston._waves(ca0, dca, iza, cb0, dcb, izb, F_ext)
        y: State = (self.x, self.v, self._s_A, self._s_B)
        if self._piston._integrate(y, self.stuck, self.direction, h) < 0:
            self._fault = TOO_STIFF
            return KERNEL_PYTHON
        if not self._piston._finite():
            self._fault = NON_FINITE_STATE
            return KERNEL_PYTHON
        y = (self._piston.y0, self._piston.y1, self._piston.y2, self._piston.y3)
        self.x, self.v, self._s_A, self._s_B = y
        pa: cython.double = y[2]
        pb: cython.double = y[3]
        if self._has_floor:
            pa, pb = self._cavities()
        self.p_A, self.p_B = pa, pb
        self.stuck, self.direction = self._piston.stuck, self._piston.d
        self.F_friction = self.friction._force(self.stuck, self._piston._drive(y), y[1], self.direction)
        self.q_A = (cA - pa) * iza  # q = (c - p)/Zc with the new wave
        self.q_B = (cB - pb) * izb
        if not isfinite(self.q_A + self.q_B + self.F_friction) or (self._newly_below_vacuum(pa, 0) | self._newly_below_vacuum(pb, 1)):
            return KERNEL_CHECK
        return KERNEL_DONE

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _cavities(self) -> tuple[cython.double, cython.double]:
        """The chamber pressures ``max(s, p_v)`` of the state now, and the cavity volumes
        (:func:`models.cavitation.lumped_cavity`, at the chambers' volumes now)."""
        floor: cython.double = self._piston.floor
        ap: cython.double = self._piston.ap
        pa: cython.double = floor if floor > self._s_A else self._s_A
        pb: cython.double = floor if floor > self._s_B else self._s_B
        self.cavity_volume_A = lumped_cavity(self._piston.va0 + ap * self.x, self._s_A, floor, self._cavity_stiffness)
        self.cavity_volume_B = lumped_cavity(self._piston.vb0 - ap * self.x, self._s_B, floor, self._cavity_stiffness)
        return pa, pb

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """Report what the kernel found (:class:`~models.interface.Model`).

        Raises
        ------
        StepError
            If an input is not finite, a port has no C-type component connected (``Zc <= 0``),
            the dynamics are too fast for the step, or the state overflows.
        """
        if code == KERNEL_CHECK:
            if not math.isfinite(self.q_A + self.q_B + self.F_friction):
                raise non_finite_outputs(self, t, h)
            note_vacuum(self, t + h)
            return
        fault, piston = self._fault, self._piston
        if fault == NON_FINITE_INPUT:
            raise non_finite_inputs(self, t)
        if fault == UNCONNECTED:
            require_connected(t, A=self.Zc_A, B=self.Zc_B)
        if fault == TOO_STIFF:
            substeps(piston.fault_h, piston.fault_rate)
        y = (piston.y0, piston.y1, piston.y2, piston.y3)
        raise StepError(f"the cylinder state became non-finite at t = {t + h:.9g} s: x = {y[0]}, v = {y[1]}, "
                        f"A.p = {y[2]}, B.p = {y[3]}")

    def _kernel_variables(self) -> dict[str, int]:
        return {"c_A": cython.cast(cython.Py_ssize_t, cython.address(self.c_A)),
                "Zc_A": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_A)),
                "c_B": cython.cast(cython.Py_ssize_t, cython.address(self.c_B)),
                "Zc_B": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_B)),
                "F_ext": cython.cast(cython.Py_ssize_t, cython.address(self.F_ext)),
                "p_A": cython.cast(cython.Py_ssize_t, cython.address(self.p_A)),
                "q_A": cython.cast(cython.Py_ssize_t, cython.address(self.q_A)),
                "p_B": cython.cast(cython.Py_ssize_t, cython.address(self.p_B)),
                "q_B": cython.cast(cython.Py_ssize_t, cython.address(self.q_B)),
                "x": cython.cast(cython.Py_ssize_t, cython.address(self.x)),
                "v": cython.cast(cython.Py_ssize_t, cython.address(self.v)),
                "F_friction": cython.cast(cython.Py_ssize_t, cython.address(self.F_friction)),
                "cavity_volume_A": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume_A)),
                "cavity_volume_B": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume_B))}
