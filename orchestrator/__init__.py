"""Orchestration and analyses: scenarios, the system graph, the Courant-step master, results, CLI.

The orchestrator talks to components only through their FMUs (FMPy), and finds variables by
name. ``orchestrate`` (:mod:`orchestrator.cli`) is the command line.
"""
