"""FMI 2.0 co-simulation slaves, one per component, built with pythonfmu by ``build_fmus.py``.

Each ``*_slave.py`` module declares one slave class named like its FMU (``Line``, ``Cylinder``,
...) that wraps the matching ``models`` component through :mod:`fmus._component`.
"""

SLAVES = {
    "Line": "line_slave",
    "Volume": "volume_slave",
    "Servovalve": "servovalve_slave",
    "Cylinder": "cylinder_slave",
    "SignalSource": "signal_source_slave",
    "PressureSource": "pressure_source_slave",
    "FlowSource": "flow_source_slave",
    "PIDController": "pid_controller_slave",
    "VSSController": "vss_controller_slave",
}
"""FMU model name -> slave module in this package."""
