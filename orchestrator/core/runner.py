"""Scenario to results in one call: what ``orchestrate run`` does, for the CLI, tests and analyses.

    system = load("scenarios/pulse_test.yaml", overrides=["line_a.length=100 in"])
    prepared, result = simulate(system)
    longer = system.with_parameters({"line_a.length": "200 in", "line_b.length": 5.08})
    built = from_mapping({"stop_time": 0.1, "components": {...}, "connections": [...]}, "my study")

:func:`load` builds the FMUs first if they are missing or older than the sources.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

from .backend import Backend
from .catalog import Catalog
from .master import Prepared, Result, prepare, run
from .schema import load_scenario, scenario_from_mapping
from .system import System, resolve

FMU_DIR_VARIABLE = "SERVO_FMU_DIR"


def default_fmu_dir() -> Path:
    """``$SERVO_FMU_DIR`` if set, else ``build/fmus`` of this repository."""
    if os.environ.get(FMU_DIR_VARIABLE):
        return Path(os.environ[FMU_DIR_VARIABLE])
    import build_fmus

    return build_fmus.DEFAULT_DEST


def catalog(fmu_dir: Path | None = None, build: bool = True, say: Callable[[str], None] = print) -> Catalog:
    """The component types in ``fmu_dir``, building the FMUs first if they are stale."""
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    if build:
        import build_fmus

        build_fmus.ensure_built(fmu_dir, say)
    return Catalog.from_folder(fmu_dir)


def load(path: str | Path, overrides: list[str] = (), fmu_dir: Path | None = None, build: bool = True,
         say: Callable[[str], None] = print) -> System:
    """Load, check and resolve a scenario; raise :class:`~orchestrator.core.errors.ScenarioError`."""
    scenario = load_scenario(path, list(overrides))
    return resolve(scenario, catalog(fmu_dir, build, say))


def from_mapping(data, source: str = "<scenario>", fmu_dir: Path | None = None, build: bool = True,
                 say: Callable[[str], None] = print) -> System:
    """A system from a mapping with a scenario file's keys and values (numbers in SI, or quantities
    such as ``"10 in"``), checked as a file is; ``source`` names it in the messages. Raise
    :class:`~orchestrator.core.errors.ScenarioError`."""
    return resolve(scenario_from_mapping(data, source), catalog(fmu_dir, build, say))


def backend(name: str = "fmu") -> Backend:
    """A new backend: ``"fmu"`` (FMPy, the default) or ``"in-process"`` (``models`` directly)."""
    if name == "fmu":
        from .fmu_backend import FmuBackend

        return FmuBackend()
    if name == "in-process":
        from .inprocess import InProcessBackend

        return InProcessBackend()
    raise ValueError(f"unknown backend {name!r} (backends: fmu, in-process)")


def simulate(system: System, backend_name: str = "fmu", progress: Callable[[float, float], None] | None = None,
             recorder=None) -> tuple[Prepared, Result]:
    """Set up, run and close one co-simulation of ``system`` (``recorder``: see :func:`master.run`)."""
    prepared = prepare(system, backend(backend_name))
    try:
        return prepared, run(prepared, progress, recorder)
    finally:
        prepared.close()
