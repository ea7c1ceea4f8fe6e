"""Orchestration and analyses: scenarios, the system graph, the Courant-step master, results, CLI.

The orchestrator talks to components only through their FMUs (FMPy), and finds variables by
name. :mod:`orchestrator.core` is the co-simulation core, :mod:`orchestrator.analyses` what the
commands compute, :mod:`orchestrator.exports` the system for other FMI tools, and
:mod:`orchestrator.commands` one module per ``orchestrate`` command, which
:mod:`orchestrator.cli` (the command line) loops over.
"""
