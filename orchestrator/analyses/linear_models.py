"""The linear models of a scenario's servo system, from the same parameters the co-simulation uses.

A scenario is a servo system when it has one ``Servovalve`` and one ``Cylinder`` joined by a
``Line`` from valve port A to chamber A and another from chamber B to valve port B (the seed
system of the thesis). :func:`servo_parts` finds them through the connections, whatever the
instance names, and returns the ``models`` parameter objects the linear models take.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from models import CylinderParameters, LineParameters, ServovalveParameters
from models import linear

from ..core.system import System


class NotAServoSystem(ValueError):
    """The scenario is not valve - line - cylinder - line - valve; the message says what is missing."""


@dataclass(frozen=True)
class ServoParts:
    valve: ServovalveParameters
    line_a: LineParameters
    line_b: LineParameters
    cylinder: CylinderParameters
    names: dict[str, str]
    """Which instance plays which part."""

    def lumped_mass(self, current: float) -> linear.LumpedMassModel:
        return linear.lumped_mass_model(self.valve, self.line_a, self.line_b, self.cylinder, current)

    def network(self, current: float, frequency_hz: np.ndarray, model: str) -> np.ndarray:
        return linear.network_response(self.valve, self.line_a, self.line_b, self.cylinder, current,
                                       frequency_hz, model)


def _build(cls, values: dict):
    names = {f.name for f in fields(cls)}
    return cls(**{k: v for k, v in values.items() if k in names})


def servo_parts(system: System) -> ServoParts:
    """The valve, lines and cylinder of ``system``; raise :class:`NotAServoSystem` otherwise."""
    by_type: dict[str, list[str]] = {}
    for name, inst in system.instances.items():
        by_type.setdefault(inst.type.name, []).append(name)
    for needed in ("Servovalve", "Cylinder"):
        if len(by_type.get(needed, [])) != 1:
            raise NotAServoSystem(f"the linear models need exactly one {needed}; the scenario has "
                                  f"{len(by_type.get(needed, []))}")
    valve, cylinder = by_type["Servovalve"][0], by_type["Cylinder"][0]
    feeds = {(link.src[0], link.src[1]): link.dst for link in system.links}

    def line_between(valve_port, cylinder_port):
        a = feeds.get((valve, f"{valve_port}.p"))
        b = feeds.get((cylinder, f"{cylinder_port}.p"))
        if a is None or b is None or a[0] != b[0] or system.instances[a[0]].type.name != "Line":
            raise NotAServoSystem(f"the linear models need one Line from {valve}.{valve_port} to "
                                  f"{cylinder}.{cylinder_port}")
        return a[0]

    line_a, line_b = line_between("A", "A"), line_between("B", "B")
    params = {name: inst.parameters for name, inst in system.instances.items()}
    lines = {}
    for name in (line_a, line_b):
        values = dict(params[name])
        values["sections"] = values.get("sections") or 1  # the linear models do not discretise
        values["time_step"] = 0.0
        lines[name] = _build(LineParameters, values)
    return ServoParts(_build(ServovalveParameters, params[valve]), lines[line_a], lines[line_b],
                      _build(CylinderParameters, params[cylinder]),
                      {"valve": valve, "line_a": line_a, "line_b": line_b, "cylinder": cylinder})
