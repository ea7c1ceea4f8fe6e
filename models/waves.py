"""The waves at a Q-type port: ``p = c - Zc q``, and the wave interpolated over a step.

A Q-type port (a valve port, a cylinder chamber, a boundary source; :mod:`models.interface`)
takes the wave ``c`` [Pa] and impedance ``Zc`` [Pa*s/m^3] of the connected C-type component and
publishes ``p`` [Pa] and ``q`` [m^3/s], which meet ``p = c - Zc q`` (DESIGN section 2):
:func:`port_flow` and :func:`port_pressure` solve it for the one or the other. A component that
integrates over its step sees the wave go linearly from the value received at the previous
communication point to the new one (:mod:`models.interface`, "Timing"); an
:class:`ArrivingWave` per port keeps that previous value and gives the ramp.
"""

from __future__ import annotations

import cython


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def port_flow(c: cython.double, p: cython.double, z: cython.double) -> cython.double:
    """The flow into a Q-type port at pressure ``p``, from ``p = c - Zc q``.

    Parameters
    ----------
    c, p : float
        [Pa] the wave arriving at the port, and the port's pressure.
    z : float
        [Pa*s/m^3] the impedance ``Zc`` of the connected C-type component (> 0).

    Returns
    -------
    float
        [m^3/s] ``q = (c - p)/Zc``, from the C-type side into the Q-type side.
    """
    return (c - p) / z


@cython.ccall
@cython.nogil
@cython.exceptval(check=False)
def port_pressure(c: cython.double, z: cython.double, q: cython.double) -> cython.double:
    """The pressure of a Q-type port that takes the flow ``q``: ``p = c - Zc q``.

    Parameters
    ----------
    c, z : float
        The wave [Pa] arriving at the port and the impedance ``Zc`` [Pa*s/m^3] of the connected
        C-type component.
    q : float
        [m^3/s] the flow into the port from the C-type side (``-Q`` where the port delivers ``Q``).

    Returns
    -------
    float
        [Pa] the port pressure.
    """
    return c - z * q


@cython.cclass
class ArrivingWave:
    """The wave arriving at one Q-type port of a component that integrates over its step.

    The wave received at communication point ``t_n`` arrives at ``t_{n+1}``, the one received
    at ``t_{n-1}`` at ``t_n`` (module docstring, "Timing"), so within the step from ``t_n`` the
    wave is ``c(s) = c0 + dc s``, from the previous value ``c0`` to the new one. This keeps
    ``c0`` from one step to the next.
    """

    def __init__(self) -> None:
        """No wave received yet (``previous`` is 0 until :meth:`start`)."""
        self.previous = 0.0
        """[Pa] the wave received at the previous communication point."""

    def start(self, c: float, z: float, p: float) -> float:
        """Take the wave received at the start time; the port's flow then.

        Parameters
        ----------
        c : float
            [Pa] the wave received at the start time.
        z : float
            [Pa*s/m^3] the connected component's impedance ``Zc``.
        p : float
            [Pa] the port's initial pressure.

        Returns
        -------
        float
            [m^3/s] the initial port flow ``(c - p)/Zc`` (:func:`port_flow`).
        """
        self.previous = c
        return port_flow(c, p, z)

    def over_step(self, c: float, z: float, h: float) -> tuple[float, float, float]:
        """Take the wave received now, for the step of length ``h`` it ends.

        Parameters
        ----------
        c : float
            [Pa] the new wave, which arrives at the end of the step.
        z : float
            [Pa*s/m^3] the connected component's impedance ``Zc`` (> 0).
        h : float
            [s] the step.

        Returns
        -------
        c0 : float
            [Pa] the wave at the start of the step (the one received before).
        dc : float
            [Pa/s] its slope ``(c - c0)/h`` over the step.
        inv_z : float
            [m^3/(Pa*s)] ``1/Zc``, with which the port flow is ``(c - p) inv_z``.
        """
        return self._over_step(c, z, h)

    @cython.cfunc
    @cython.nogil
    @cython.exceptval(check=False)
    def _over_step(self, c: cython.double, z: cython.double,
                   h: cython.double) -> tuple[cython.double, cython.double, cython.double]:
        """:meth:`over_step`, for compiled steps."""
        c0: cython.double = self.previous
        self.previous = c
        return c0, (c - c0) / h, 1.0 / z
