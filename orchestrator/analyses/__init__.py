"""The analyses on top of the co-simulation core, one command module per ``orchestrate`` command.

A command module is named after its command and has ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``; it reads the command line and prints, and
imports what it runs only when it runs (``orchestrate --help`` stays fast). What it runs lives in
modules named for what they are: :mod:`.response` (the figures of a response, shared),
:mod:`.system_identification` and :mod:`.identify_report` (``identify``), :mod:`.control_design`,
:mod:`.tune_report` and :mod:`.vss_report` (``tune``, ``vss-check``), :mod:`.comparison`
(``compare``), :mod:`.grid_sweep` (``sweep``), :mod:`.line_study_report` (``line-study``) and
:mod:`.linear_models` (the linear models of a servo system).
"""

INPUT = "valve.i"
"""The input an analysis takes unless told otherwise: the servovalve's current."""
OUTPUT = "cylinder.v"
"""The output an analysis takes unless told otherwise: the piston velocity."""
