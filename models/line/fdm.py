"""The thesis's quasi-explicit finite-difference line (eq 18-25, Appendix B), for the line studies.

With ``C = A/beta`` and ``L = rho/A`` per unit length, ``ra = dt/dx``, nodes ``1..n``:

    p_i^j     = -(ra/2C) (Q_{i+1}^j - Q_{i-1}^j) + p_i^(j-1)                  (eq 20)
    Q_i^(j+1) = -(ra/2L) (p_{i+1}^j - p_{i-1}^j) + Q_i^j - (R dt/L) Q_i^j      (eq 21)

with one-sided differences at the end nodes (eq 22-25). The boundaries of the thesis's study:
a flow imposed at node 1, a pressure imposed at node n. ``order = "qp"`` is Appendix B's
program (the flows first, from the pressures of the step before, then the pressures from the
new flows); ``"pq"`` swaps the two (the "difference order change" of Figures 21-22). Not
copied: Appendix B clamps every pressure at 0 (DESIGN section 6).

This is the thesis's model, kept for comparison; it needs no FMU.
"""

from __future__ import annotations

import numpy as np

from .parameters import LineParameters


def fdm_line(line: LineParameters, inlet_flow: float, outlet_pressure: float, dt: float, t_end: float,
             order: str = "qp") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thesis's finite-difference line (eq 18-25) from rest, driven from ``t = 0`` on.

    Parameters
    ----------
    line : LineParameters
        The line; its ``sections`` give ``n = sections + 1`` nodes at ``x = k L / sections``.
    inlet_flow : float
        [m^3/s] the flow imposed at node 1.
    outlet_pressure : float
        [Pa] the pressure imposed at node n.
    dt : float
        [s] the time step.
    t_end : float
        [s] the end time (``round(t_end/dt)`` steps).
    order : str, optional
        ``"qp"`` (Appendix B: flows first, the default) or ``"pq"`` (pressures first).

    Returns
    -------
    t, p, q : numpy.ndarray
        Times [s], and pressures [Pa] and flows [m^3/s] as ``(steps + 1, n)`` arrays.

    Raises
    ------
    ValueError
        If ``order`` is neither ``"qp"`` nor ``"pq"``.
    """
    if order not in ("qp", "pq"):
        raise ValueError(f"order must be 'qp' or 'pq', not {order!r}")
    n = line.sections + 1
    dx = line.length / line.sections
    c, ell, r = line.area / line.bulk_modulus, line.density / line.area, line.resistance
    ra = dt / dx
    steps = int(round(t_end / dt))
    p, q = np.zeros(n), np.zeros(n)
    ps, qs = [p.copy()], [q.copy()]

    def flows():
        q_old = q.copy()
        q[1:-1] = -0.5 * (ra / ell) * (p[2:] - p[:-2]) + q_old[1:-1] - (r * dt / ell) * q_old[1:-1]
        q[-1] = -(ra / ell) * (p[-1] - p[-2]) + q_old[-1] - (r * dt / ell) * q_old[-1]
        q[0] = inlet_flow

    def pressures():
        p[1:-1] = -0.5 * (ra / c) * (q[2:] - q[:-2]) + p[1:-1]
        p[0] = -(ra / c) * (q[1] - q[0]) + p[0]
        p[-1] = outlet_pressure

    for _ in range(steps):
        if order == "qp":
            flows()
            pressures()
        else:
            pressures()
            flows()
        ps.append(p.copy())
        qs.append(q.copy())
    return np.arange(steps + 1) * dt, np.array(ps), np.array(qs)
