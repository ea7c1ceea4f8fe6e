"""One registry of components: ``models.COMPONENTS``; the slaves and the FMUs follow from it."""

import importlib
from pathlib import Path

import fmus
from fmus import SLAVES, slave_module
from models import COMPONENTS

FMUS = Path(fmus.__file__).parent


def test_every_component_has_its_slave_and_every_slave_its_component():
    assert list(SLAVES) == list(COMPONENTS)
    on_disk = {path.stem for path in FMUS.glob("*_slave.py")}
    assert on_disk == set(SLAVES.values())
    for name, module in SLAVES.items():
        slave = getattr(importlib.import_module(f"fmus.{module}"), name)
        assert slave.model_class is COMPONENTS[name]


def test_slave_module_names():
    assert slave_module("Line") == "line_slave"
    assert slave_module("SignalSource") == "signal_source_slave"
    assert slave_module("PIDController") == "pid_controller_slave"
    assert slave_module("VSSController") == "vss_controller_slave"
