"""Physics of the servo system in SI units, no FMI: Python in Cython's pure-Python mode, compiled
at install (:mod:`models._compiled`), so that a step runs without Python.

Each component is a :class:`~models.interface.Model` with a frozen, checked parameter
dataclass, declared inputs and outputs, and ``step(t, h)`` (its compiled kernel, and Python for
what the kernel leaves). ``COMPONENTS`` maps the component names (the FMU model names) to the
model classes.

A component of several modules is a package (:mod:`models.line`, :mod:`models.valve`,
:mod:`models.cylinder`); one of a single module is a module (:mod:`models.volume`,
:mod:`models.sources`, :mod:`models.signal`, :mod:`models.controller`). What several components
share stays at the top (:mod:`models.interface`, :mod:`models.numerics`, :mod:`models.cavitation`, ...).
"""

from . import _compiled  # noqa: F401  first: the compiled modules, or their sources where one changed
from .controller import PIDController, PIDControllerParameters, VSSController, VSSControllerParameters
from .cylinder import Cylinder, CylinderParameters
from .interface import Model, StepError, Var
from .line import Line, LineParameters
from .parameters import ParameterError, Parameters
from .signal import SignalSource, SignalSourceParameters
from .sources import FlowSource, FlowSourceParameters, PressureSource, PressureSourceParameters
from .valve import Servovalve, ServovalveParameters
from .volume import Volume, VolumeParameters

COMPONENTS: dict[str, type[Model]] = {
    "Line": Line,
    "Volume": Volume,
    "Servovalve": Servovalve,
    "Cylinder": Cylinder,
    "SignalSource": SignalSource,
    "PressureSource": PressureSource,
    "FlowSource": FlowSource,
    "PIDController": PIDController,
    "VSSController": VSSController,
}

__all__ = [
    "COMPONENTS", "Cylinder", "CylinderParameters", "FlowSource", "FlowSourceParameters", "Line",
    "LineParameters", "Model", "PIDController", "PIDControllerParameters", "ParameterError", "Parameters",
    "PressureSource", "PressureSourceParameters",
    "Servovalve", "ServovalveParameters", "SignalSource", "SignalSourceParameters", "StepError", "Var",
    "VSSController", "VSSControllerParameters", "Volume", "VolumeParameters",
]
