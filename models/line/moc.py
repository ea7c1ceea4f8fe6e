"""Transmission line by the method of characteristics (MOC), a C-type TLM component.

Governing equations (thesis eq 7-10, the "average friction" model): for the pressure ``P`` and
volume flow ``Q`` (positive from end ``a`` towards end ``b``) in a line of area ``A``,

    dP/dx + (rho/A) dQ/dt + R Q = 0,      dQ/dx + (A/beta) dP/dt = 0,

with the steady laminar resistance per unit length ``R = 128 mu / (pi D^4)`` (eq 9). Along the
characteristics ``dx/dt = +-c0``, ``c0 = sqrt(beta/rho)`` (eq 26, 96), with the friction term
integrated by the trapezoidal rule (eq 27-28) and ``B = Zc + R dx/2``, ``Bm = Zc - R dx/2``:

    C+:  P_i + B Q_i = P_{i-1} + Bm Q_{i-1} = CP        (values one step earlier)
    C-:  P_i - B Q_i = P_{i+1} - Bm Q_{i+1} = CM
    P_i = (CP + CM) / 2,   Q_i = (CP - CM) / (2 B).

The line has ``N`` sections and ``N + 1`` nodes; its step is ``h = L / (N c0)`` (Courant
number 1). Both ends are C-type ports (DESIGN section 2): end ``a`` publishes ``c = CM`` of
node 1 and end ``b`` ``c = CP`` of node ``N-1``, with ``Zc = B``; the Q-type neighbour then
solves ``p = c - Zc q`` and returns ``p``, ``q`` as the end node's values for the next step.
A wave therefore needs exactly ``N`` steps, ``L/c0``, from one end to the other.

With one section the end nodes are each other's neighbours: ``c_a`` is computed from the
inputs at ``b`` at the same communication point (a declared direct feed-through, no delay
added by the coupling).

When the orchestrator runs a line at a step that is not its natural one (several lines, one
step), the effective wave speed becomes ``c = L/(N h)``. The line keeps its capacitance
``A L / beta`` exact and adjusts ``Zc = beta / (A c)`` (Hopsan's hose does the same); the
deviation ``c/c0 - 1`` is published.

A host that steps at a fixed step of its own (fmuCheck, Simulink, Dymola) may first step the line
at a step ``h`` other than its own, shorter or longer: before its first step the line then fits
itself to it, as if ``time_step = h`` and ``sections = max(1, round(L/(c0 h)))`` had been set,
which keeps the wave speed within ``1/(2 N)`` of ``c0``, and notes what it fitted as a warning
(its ``Zc`` changes from that step on). A step longer than ``L/c0``, one that would break a
parameter's rule and any other step after the first are refused as before, but a master's last
step: shorter than the line's and ending at the stop time the master gave (or, where it gave
none, as OMSimulator, any shorter step), taken as the line's own step with the outputs
interpolated linearly to its end and a warning; a step after it is refused.

``friction: unsteady`` adds Zielke's frequency-dependent part of laminar wall friction (the
thesis has only the steady "average" part): ``R Q`` becomes ``R Q + (R/2) int W dQ/dt``, the
weighting function W a sum of exponentials evaluated recursively (:mod:`models.line.weighting`). The
nodes are then stored as ``P``, ``Q`` with the terms' states (see
:class:`~models.line.unsteady.UnsteadyFriction`); ports, step and waves are as above, with ``Zc``
grown by the implicit part of the friction.

``initial_flow`` starts the line in a steady flow ``Q0`` (towards ``b``): the nodes' pressures fall
from ``initial_pressure`` at ``a`` by the discrete steady drop ``R x Q0`` (``P_i - P_{i-1} = (Bm - B)
Q0``, exactly steady under the scheme), as a water hammer by a valve closure starts.
``cavitation: dvcm`` adds the discrete vapour cavity model at the interior nodes (no pressure
below ``vapour_pressure``, absolute; Wylie & Streeter 1993 ch. 8; :mod:`models.line.cavitation`),
with ``friction: steady`` or ``none``; ``cavity_volume`` is the cavities' total volume.

Where the thesis is wrong (DESIGN section 6): its programs set the wave speed from the grid,
``Co := dx/(dt/2)``, instead of from the fluid, so more sections make the wave slower and the
delay longer; its "abnormally long delay" above four sections (Figures 37-40) is that artifact.
Here ``c0`` comes from ``beta`` and ``rho`` and the step from ``c0``. For comparison only,
``thesis_grid_step = h`` (the thesis's integrator step, 0.1 ms) switches that artifact on: the
thesis's sweep (Appendix E, ``LineA``) updates the even nodes of its ``2N+1``-node grid and then
the odd ones from them in each step, so a wave crosses one section ``dx = L/N`` per step, whatever
``c0``: the line's wave travel time becomes ``N h`` and its wave speed ``L/(N h)``, while the
impedance is the program's ``Co*L = rho Co / A`` with ``Co := dx/(dt/2) = 2 dx / h``. Neither
follows from the oil; the line then runs at the step ``h`` (and so does the master).
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import isfinite

from ..interface import (Model, Var, c_port, is_last_step, non_finite_inputs, non_finite_outputs, ports,
                         refuse_after_last_step, require_step)
from .cavitation import KERNEL_CAVITIES, line_cavities
from .unsteady import KERNEL_FRICTIONS, UnsteadyFriction, line_friction
from .parameters import LineParameters

if not cython.compiled:  # compiled: cimported (moc.pxd)
    from ..interface import KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON

__all__ = ["Line"]

@cython.cclass
class Line(Model):
    """MOC line with C-type ports ``a`` and ``b`` (see the module docstring).

    The interior nodes are kept by the line's wall friction strategy
    (:mod:`models.line.friction`), which the step asks to move the waves on. Without unsteady
    friction they are stored as the two characteristic values that arrived at them, ``u = CP``
    and ``w = CM``; then ``P = (u + w)/2``, ``Q = (u - w)/(2B)``, and the values a node sends on
    are ``P + Bm Q = w + alpha (u - w)`` to the right and ``P - Bm Q = u - alpha (u - w)`` to
    the left, with ``alpha = Zc / B``. One step is four array operations whatever ``N``.
    """

    Parameters = LineParameters
    DESCRIPTION = "Hydraulic line by the method of characteristics (C-type TLM ports a and b)"
    INPUTS, OUTPUTS = ports(c_port("a", "end a"), c_port("b", "end b"))
    OUTPUTS = OUTPUTS + (Var("p_mid", "Pa", "pressure at the middle of the line, x = L/2 (node N/2; for an odd N "
                             "the mean of the two nodes beside the middle)"),
                         Var("cavity_volume", "m3", "total volume of the vapour cavities at the interior nodes "
                             "(cavitation 'dvcm'; 0 without)"))
    CALCULATED = (
        Var("communication_step", "s", "communication step the line needs: time_step, or L/(sections*c0)"),
        Var("wave_travel_time", "s", "time a wave takes from end to end, L/c0"),
        Var("wave_speed_deviation", "1", "relative deviation of the effective wave speed L/(N*h) from c0"),
    )
    # With one section, c at one end is computed from the other end's p and q of the same
    # instant; with more it depends on the interior only. The declaration covers both.
    FEEDTHROUGH = {"a.c": ("b.p", "b.q"), "b.c": ("a.p", "a.q")}

    def __init__(self, params: LineParameters):
        """Set the line at its ``initial_pressure``, at rest or in the steady ``initial_flow``.

        Parameters
        ----------
        params : LineParameters
            The line's parameters.

        Raises
        ------
        ParameterError
            If a parameter breaks its rule (:meth:`LineParameters.problems` lists them all).
        """
        super().__init__(params)
        p = self.params
        self._stepped = False
        self._ended_at = math.nan  # where a shorter last step ended (_last_step)
        self._discretise()
        self.p_a = self.p_b = float(p.initial_pressure)
        if p.initial_flow != 0.0:  # steady flow: the ends' flows
            q0, self.p_b = float(p.initial_flow), float(p.initial_node_pressures()[-1])
            self.q_a, self.q_b = -q0, q0

    def _discretise(self) -> None:
        """The sections, step, friction strategy and starting waves of :attr:`params` (the inputs
        are not touched: :meth:`_fit` keeps those a host has set)."""
        p = self.params
        n = p.sections
        self.sections = n
        self.h = p.communication_step
        self._why = (f"its time_step; {n} sections" if p.time_step > 0
                     else "its thesis_grid_step" if p.thesis_grid_step > 0
                     else f"length/(sections*c0) = {p.length:.6g} m/({n}*{p.wave_speed:.6g} m/s)")
        self.friction = line_friction(p) if p.cavitation == "none" else line_cavities(p)
        """The wall friction strategy, which keeps the interior nodes (:mod:`models.line.friction`;
        with ``cavitation: dvcm`` its cavities too, :mod:`models.line.cavitation`)."""
        self.B, self.Bm = self.friction.B, self.friction.Bm
        self.Zc_a = self.Zc_b = self.friction.Zc
        p0 = float(p.initial_pressure)
        self._c_a = self._c_b = self._p_ends = p0
        if p.initial_flow != 0.0:  # steady flow: the waves leaving the end nodes
            q0, pb = float(p.initial_flow), float(p.initial_node_pressures()[-1])
            self._c_a, self._c_b = p0 - self.Zc_a * q0, pb + self.Zc_b * q0
            self._p_ends = 0.5 * (p0 + pb)
        # bound once: with one section the line is entirely in the waves and has no interior
        self._advance = self._hold_ends if n == 1 else self.friction.advance
        self._fast = type(self.friction) in KERNEL_FRICTIONS + KERNEL_CAVITIES
        """Whether the compiled :meth:`_kernel` takes the step (steady friction or none, with cavities or not)."""
        self._steady = self.friction if self._fast else None
        self.p_mid = self._mid_pressure()
        self.cavity_volume = self.friction.cavity_volume

    def _fit(self, h: float) -> bool:
        """Before its first step, fit the line to a host's step ``h`` [s], as if ``time_step
        = h`` and ``sections = round(L/(c0 h))`` had been set (:meth:`LineParameters.sections_for`;
        ``|c/c0 - 1| <= 1/(2 N)``); note what it fitted in :attr:`warnings`.

        Returns
        -------
        bool
            Whether it fitted: not for a step longer than the wave travel time, nor where those
            parameters would be refused (the thesis's grid, more than ``MAX_SECTIONS`` sections).
        """
        p = self.params
        if h > p.wave_travel_time:
            return False
        fitted = p.replace(time_step=h, sections=p.sections_for(h))
        if fitted.problems():
            return False
        self.params, zc = fitted, self.Zc_a
        self._discretise()
        self._why = f"the host's first step, to which it fitted {fitted.sections} sections"
        self.warnings.append(f"fitted to the host's step {h:.9g} s before its first step (its own was "
                             f"{p.communication_step:.9g} s, {p.sections} sections): {fitted.sections} sections, "
                             f"wave speed {fitted.effective_wave_speed:.6g} m/s, {100 * fitted.wave_speed_deviation:+.3g} "
                             f"% off c0 = {p.wave_speed:.6g} m/s; the outputs a.Zc, b.Zc are "
                             f"{self.Zc_a:.6g} Pa.s/m3 from this step on (were {zc:.6g})")
        return True

    @property
    def unsteady(self) -> bool:
        """Whether the line has unsteady friction (its nodes are then ``P``, ``Q``, ``y``)."""
        return isinstance(self.friction, UnsteadyFriction)

    # The friction's state under the names studies and tests read: the arrays themselves, so
    # that setting an element sets the state. u, w without unsteady friction; P, Q, y with it.
    u = property(lambda self: self.friction.u, doc="CP arrived at nodes 1..N-1 [Pa] (steady friction or none).")
    w = property(lambda self: self.friction.w, doc="CM arrived at nodes 1..N-1 [Pa] (steady friction or none).")
    P = property(lambda self: self.friction.P, doc="pressure at nodes 0..N [Pa] (unsteady friction).")
    Q = property(lambda self: self.friction.Q, doc="flow towards b at nodes 0..N [m^3/s] (unsteady friction).")
    y = property(lambda self: self.friction.y, doc="states of the weighting's terms per node (unsteady friction).")
    weights = property(lambda self: self.friction.weights, doc="the weighting function (unsteady friction).")
    # Outputs are read at communication points: the waves leaving the nodes next to the ends.
    # With one section they feed through from the other end's inputs (_refresh); p_mid and
    # cavity_volume are attributes, set by each step.
    @property
    def c_a(self) -> float:
        """[Pa] the wave published at end ``a`` (output ``a.c``)."""
        self._refresh()
        return self._c_a

    @property
    def c_b(self) -> float:
        """[Pa] the wave published at end ``b`` (output ``b.c``)."""
        self._refresh()
        return self._c_b

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _refresh(self) -> cython.void:
        """With one section, the waves from the other end's inputs of the same instant."""
        if self.sections == 1:
            self._c_a = self.p_b - self.Bm * self.q_b
            self._c_b = self.p_a - self.Bm * self.q_a

    def _mid_pressure(self) -> float:
        """[Pa] output ``p_mid``, the pressure at ``x = L/2``: node ``N/2``, or for an odd ``N``
        the mean of the two nodes beside the middle. With one section those are the ends, taken
        as they were at the start of the last step (so that the output does not feed through
        from the inputs)."""
        n = self.sections
        if n == 1:
            return self._p_ends
        node_pressure = self.friction.node_pressure
        return 0.5 * (node_pressure(n // 2) + node_pressure(n - n // 2))

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _kernel(self, t: cython.double, h: cython.double) -> cython.int:
        """The step compiled (:class:`~models.interface.Model`): the waves one section on, from
        ``t`` to ``t + h``, with the end inputs held: at the line's own step and with finite inputs,
        with each friction and cavity strategy shipped; anything else is :meth:`_after_kernel`'s."""
        if not self._fast or h != self.h:
            return KERNEL_PYTHON
        pa: cython.double = self.p_a
        qa: cython.double = self.q_a
        pb: cython.double = self.p_b
        qb: cython.double = self.q_b
        if not isfinite(pa + qa + pb + qb):
            return KERNEL_PYTHON
        n: cython.int = self.sections
        self._stepped = True
        if n == 1:  # _hold_ends: the waves follow from the inputs
            self._p_ends = 0.5 * (pa + pb)
            self.p_mid = self._p_ends
            return KERNEL_DONE
        self._steady._advance(pa, qa, pb, qb)
        self._c_a = self._steady.wave_a
        self._c_b = self._steady.wave_b
        self.cavity_volume = self._steady.cavity_volume
        self.p_mid = 0.5 * (self._steady._node_pressure(n // 2) + self._steady._node_pressure(n - n // 2))
        if not isfinite(self._c_a + self._c_b):
            return KERNEL_CHECK
        return KERNEL_DONE

    def _after_kernel(self, code: int, t: float, h: float) -> None:
        """The step in Python where the kernel left it (:meth:`step`, :class:`~models.interface.Model`):
        a step of another size (within the tolerance, a host's first step it fits itself to, a
        master's shorter last step, or a rounding leftover of at most 1 ns, a
        no-op), a non-finite input, unsteady friction or cavities.

        Raises
        ------
        StepError
            If ``h`` is not the line's step, an input is not finite, or the waves overflow.
        """
        if code == KERNEL_CHECK:
            raise non_finite_outputs(self, t, h)
        refuse_after_last_step(t, h, self._ended_at)
        if h != self.h and self._stepped and is_last_step(t, h, self.h, self.stop_time):
            return self._last_step(t, h)
        if h != self.h and not require_step(h, self.h, self._why, "set the line's time_step to the master's step "
                                            "(and sections to about wave_travel_time/step)",
                                            None if self._stepped else self._fit):
            return
        pa, qa, pb, qb = self.p_a, self.q_a, self.p_b, self.q_b
        if not math.isfinite(pa + qa + pb + qb):
            raise non_finite_inputs(self, t)
        self._c_a, self._c_b = c_a, c_b = self._advance(pa, qa, pb, qb)
        self.p_mid = self._mid_pressure()
        self.cavity_volume = self.friction.cavity_volume
        self._stepped = True
        if not math.isfinite(c_a + c_b):
            raise non_finite_outputs(self, t, h)

    def _last_step(self, t: float, h: float) -> None:
        """A master's last step, shorter than the line's (:func:`~models.interface.is_last_step`):
        the line's own step, its outputs interpolated linearly to ``t + h`` between the step's
        start and end (first order in ``h``: the waves are known only at whole steps); noted in
        :attr:`warnings`. The grid ends at ``t + h``: a further step is refused."""
        old = self._c_a, self._c_b, self.p_mid, self.cavity_volume
        self.step(t, self.h)
        f = h / self.h
        new = self._c_a, self._c_b, self.p_mid, self.cavity_volume
        self._c_a, self._c_b, self.p_mid, self.cavity_volume = (a + f * (b - a) for a, b in zip(old, new))
        self._fast, self._ended_at = False, t + h  # every further step reaches _after_kernel, which refuses it
        self.warnings.append(f"a step of {h:.9g} s to {t + h:.9g} s, shorter than the line's {self.h:.9g} s, taken as "
                             "the master's last: its outputs there interpolated between whole steps; no step after it")

    def _kernel_variables(self) -> dict[str, int]:
        return {"p_a": cython.cast(cython.Py_ssize_t, cython.address(self.p_a)),
                "q_a": cython.cast(cython.Py_ssize_t, cython.address(self.q_a)),
                "p_b": cython.cast(cython.Py_ssize_t, cython.address(self.p_b)),
                "q_b": cython.cast(cython.Py_ssize_t, cython.address(self.q_b)),
                "c_a": cython.cast(cython.Py_ssize_t, cython.address(self._c_a)),
                "Zc_a": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_a)),
                "c_b": cython.cast(cython.Py_ssize_t, cython.address(self._c_b)),
                "Zc_b": cython.cast(cython.Py_ssize_t, cython.address(self.Zc_b)),
                "p_mid": cython.cast(cython.Py_ssize_t, cython.address(self.p_mid)),
                "cavity_volume": cython.cast(cython.Py_ssize_t, cython.address(self.cavity_volume))}

    def _hold_ends(self, pa: float, qa: float, pb: float, qb: float) -> tuple[float, float]:
        """One section: no interior, the waves follow from the inputs (``c_a``, ``c_b``); keep
        the mean end pressure for ``p_mid``."""
        self._p_ends = 0.5 * (pa + pb)
        return self._c_a, self._c_b
