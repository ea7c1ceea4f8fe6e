"""A component model's variables: :class:`Var`, and the TLM ports' inputs and outputs.

See :mod:`models.interface` for the TLM port types and their timing; this module declares the
variables a port consists of.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from .constants import LINE_IMPEDANCE

PA = "Pa"
FLOW = "m3/s"
IMPEDANCE = "Pa.s/m3"
OPTIONAL_PORT_IMPEDANCE = 0.0
"""[Pa*s/m^3] The start of an optional Q-type port's ``Zc``: a master leaves an unconnected input
at its start and a C-type component publishes ``Zc > 0``, so 0 means "not connected"."""


@dataclass(frozen=True)
class Var:
    """One input or output of a component model.

    Parameters
    ----------
    name : str
        Structured name, e.g. ``"A.p"`` or ``"x"``.
    unit : str
        SI unit in FMI/Modelica spelling.
    description : str
        What the variable is, for the model description and the documentation page.
    start : float, optional
        Value of an input before anything is connected to it (default 0).
    """

    name: str
    """Structured name, e.g. ``"A.p"`` or ``"x"``."""
    unit: str
    """SI unit (FMI/Modelica spelling: ``"m3/s"``, ``"Pa.s/m3"``; ``"1"`` if dimensionless)."""
    description: str
    start: float = 0.0
    """Value of an input before anything is connected to it."""

    @property
    def attr(self) -> str:
        """The model attribute holding the value: ``"A.p"`` -> ``"p_A"``."""
        port, _, var = self.name.rpartition(".")
        return f"{var}_{port}" if port else var


def c_port(port: str, where: str) -> tuple[tuple[Var, ...], tuple[Var, ...]]:
    """Inputs and outputs of a C-type port, which publishes ``c`` and ``Zc`` and takes ``p``, ``q`` in.

    Parameters
    ----------
    port : str
        The port's name, e.g. ``"a"``.
    where : str
        Where the port is, for the descriptions (``"end a"``).

    Returns
    -------
    inputs, outputs : tuple of Var
        ``<port>.p``, ``<port>.q`` and ``<port>.c``, ``<port>.Zc``.
    """
    inputs = (
        Var(f"{port}.p", PA, f"pressure at {where}, from the connected Q-type component"),
        Var(f"{port}.q", FLOW, f"flow out of {where} into the connected Q-type component"),
    )
    outputs = (
        Var(f"{port}.c", PA, f"characteristic wave arriving at {where}"),
        Var(f"{port}.Zc", IMPEDANCE, f"characteristic impedance seen at {where}"),
    )
    return inputs, outputs


def q_port(port: str, where: str, unconnected: str = "") -> tuple[tuple[Var, ...], tuple[Var, ...]]:
    """Inputs and outputs of a Q-type port, which takes ``c`` and ``Zc`` in and publishes ``p``, ``q``.

    Parameters
    ----------
    port : str
        The port's name, e.g. ``"A"``.
    where : str
        What the port belongs to, for the descriptions (``"chamber A"``).
    unconnected : str, optional
        An optional port (:data:`OPTIONAL_PORT_IMPEDANCE`): what it is while unconnected, for
        the description (``"the ideal supply pressure"``); empty (default): a required port.

    Returns
    -------
    inputs, outputs : tuple of Var
        ``<port>.c``, ``<port>.Zc`` (unconnected: the thesis's line impedance, or 0 for an
        optional port) and ``<port>.p``, ``<port>.q``.
    """
    alone, z0 = ((f"optional port; unconnected: 0, {unconnected}", OPTIONAL_PORT_IMPEDANCE) if unconnected else
                 ("unconnected: a matched line of the thesis's bore", LINE_IMPEDANCE))
    inputs = (Var(f"{port}.c", PA, f"characteristic wave arriving at {where}, from the connected C-type component"),
              Var(f"{port}.Zc", IMPEDANCE, f"characteristic impedance of the C-type component connected at {where} "
                  f"({alone})", z0))
    outputs = (
        Var(f"{port}.p", PA, f"pressure at {where}"),
        Var(f"{port}.q", FLOW, f"flow into {where} from the connected C-type component"),
    )
    return inputs, outputs


def ports(*declared: tuple[tuple[Var, ...], tuple[Var, ...]]) -> tuple[tuple[Var, ...], tuple[Var, ...]]:
    """Concatenate the inputs and outputs of several port declarations.

    Parameters
    ----------
    *declared : tuple of (inputs, outputs)
        What :func:`c_port` or :func:`q_port` return, one per port.

    Returns
    -------
    inputs, outputs : tuple of Var
        All the ports' inputs in order, and all their outputs.
    """
    inputs: list[Var] = []
    outputs: list[Var] = []
    for i, o in declared:
        inputs.extend(i)
        outputs.extend(o)
    return tuple(inputs), tuple(outputs)


def port_kinds(inputs: Iterable[Var], outputs: Iterable[Var]) -> dict[str, str]:
    """The TLM type of each port, from the variables: a port whose ``c`` is an output is C-type.

    Parameters
    ----------
    inputs, outputs : iterable of Var
        A model's declared inputs and outputs.

    Returns
    -------
    dict of str to str
        ``{port: "C" | "Q"}``; variables without a port (``"x"``) are left out.
    """
    kinds = {}
    for v in outputs:
        port, _, var = v.name.rpartition(".")
        if port and var == "c":
            kinds[port] = "C"
    for v in inputs:
        port, _, var = v.name.rpartition(".")
        if port and var == "c":
            kinds[port] = "Q"
    return kinds
