"""FMI 2.0 co-simulation slaves, one per component, built with pythonfmu by ``build_fmus.py``.

Each ``*_slave.py`` module declares one slave class named like its FMU (``Line``, ``Cylinder``,
...) that wraps the matching ``models`` component through :mod:`fmus._component`.
"""

import re

from models import COMPONENTS


def slave_module(name: str) -> str:
    """The slave module of the component ``name``: ``PIDController`` -> ``pid_controller_slave``."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", name).lower() + "_slave"


SLAVES = {name: slave_module(name) for name in COMPONENTS}
"""FMU model name -> slave module in this package, one per entry of ``models.COMPONENTS`` (the
one registry of components)."""
