"""The linear models of a scenario's servo system, from the same parameters the co-simulation uses.

A scenario is a servo system when it has one ``Servovalve`` and one ``Cylinder`` joined by a
``Line`` from valve port A to chamber A and another from chamber B to valve port B (the seed
system of the thesis). :func:`servo_parts` finds them through the connections, whatever the
instance names, and returns the ``models`` parameter objects the linear models take;
:func:`linear_block` gives their figures and frequency responses for ``orchestrate identify``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from models import CylinderParameters, LineParameters, ServovalveParameters
from models import linear

from ..core.system import System


LINEAR_OUTPUTS = {"v": "velocity", "x": "position"}
"""The cylinder's outputs the linear models give."""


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


def linear_block(system: System, output: str, current: float, frequency_hz: np.ndarray) -> tuple[dict, dict]:
    """The linear models' figures and frequency responses for ``output``, the piston's velocity or
    position, at the operating ``current`` [A].

    Returns
    -------
    block : dict
        The figures (``identified.json``'s ``linear_models``), or ``{"note": why not}``.
    curves : dict
        Each model's name and its complex response on ``frequency_hz`` [Hz] (empty with a note).
    """
    variable = output.rpartition(".")[2]
    if variable not in LINEAR_OUTPUTS:
        return {"note": f"the linear models give the piston velocity and position, not {variable}"}, {}
    try:
        parts = servo_parts(system)
    except NotAServoSystem as e:
        return {"note": str(e)}, {}
    if output != f"{parts.names['cylinder']}.{variable}":
        return {"note": f"the linear models give {parts.names['cylinder']}.v and .x"}, {}
    s = 2j * np.pi * frequency_hz
    try:
        lumped = parts.lumped_mass(current)
        with np.errstate(all="ignore"):  # the laminar lines' cosh overflows far above their modes
            networks = {model: parts.network(current, frequency_hz, model) for model in ("lossless", "laminar")}
    except (ValueError, np.linalg.LinAlgError) as e:  # no operating point: the piston cannot move
        return {"note": f"no linear model at {current * 1e3:g} mA: {e}"}, {}
    tf = lumped.velocity() if variable == "v" else lumped.position()
    spool = "" if lumped.spool is None else f", {parts.valve.spool_dynamics.replace('_', '-')} spool"
    curves = {f"lumped mass lines (eq 98){spool}": tf.freqresp(2 * np.pi * frequency_hz)[1]}
    for model, g in networks.items():
        curves[f"four-pole lines, {model}{spool}"] = g if variable == "v" else g / s
    block = {"current": current, "parts": parts.names,
             "lumped_mass": {"natural_frequency_hz": lumped.natural_frequency_hz,
                             "damping_ratio": lumped.damping_ratio, "steady_gain": lumped.steady_gain,
                             "numerator": list(tf.num), "denominator": list(tf.den)}}
    if lumped.spool is not None:  # in every model above, in series with the hydraulics
        block["spool"] = {"dynamics": parts.valve.spool_dynamics, "numerator": list(lumped.spool[0]),
                          "denominator": list(lumped.spool[1])}
    for model, g in networks.items():
        magnitude = np.abs(g)
        if np.any(np.isfinite(magnitude)):
            k = int(np.nanargmax(np.where(np.isfinite(magnitude), magnitude, np.nan)))
            block[f"{model}_lines"] = {"peak_frequency_hz": float(frequency_hz[k]),
                                       "peak_db": float(20 * np.log10(magnitude[k] / (abs(s[k]) if variable == "x"
                                                                                       else 1)))}
    return block, curves
