"""A scenario's system for other FMI tools: :mod:`.ssp` (an SSP 1.0 package, ``export-ssp``) and
:mod:`.system_fmu` (one container FMU, ``export-fmu``)."""
