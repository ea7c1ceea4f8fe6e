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
from .errors import Location, Problem, ScenarioError
from .master import Prepared, Result, prepare, run
from .schema import load_scenario, scenario_from_mapping, scenario_from_text
from .system import System, resolve

FMU_DIR_VARIABLE = "SERVO_FMU_DIR"


def default_fmu_dir() -> Path:
    """The folder of FMUs.

    Returns
    -------
    Path
        ``$SERVO_FMU_DIR`` (:data:`FMU_DIR_VARIABLE`) if set, else ``build/fmus`` of this repository.
    """
    if os.environ.get(FMU_DIR_VARIABLE):
        return Path(os.environ[FMU_DIR_VARIABLE])
    import build_fmus

    return build_fmus.DEFAULT_DEST


def catalog(fmu_dir: Path | None = None, build: bool = True, say: Callable[[str], None] = print) -> Catalog:
    """The component types in ``fmu_dir``, building the FMUs first if they are stale and the folder
    is the build's own.

    Only the project's ``build/fmus``, a folder that does not exist yet (it is created) and a
    folder a build made (:func:`build_fmus.built_here`) are ever built into; any other folder (a
    user's FMUs, an empty folder) is read as it is, and must hold FMUs.

    Parameters
    ----------
    fmu_dir : Path, optional
        The folder of FMUs (default :func:`default_fmu_dir`).
    build : bool, optional
        Build the FMUs into ``fmu_dir`` first if they are missing or older than the sources (only
        into a folder of the build's own).
    say : callable, optional
        ``say(text)`` tells the user that the FMUs are being built.

    Returns
    -------
    Catalog

    Raises
    ------
    ~orchestrator.core.errors.ScenarioError
        Located at ``--fmu-dir`` (or ``$SERVO_FMU_DIR``): a folder that cannot be created, is not a
        folder, holds no FMUs, or holds an FMU that cannot be read.
    """
    import build_fmus

    option = "--fmu-dir" if fmu_dir is not None or not os.environ.get(FMU_DIR_VARIABLE) else f"${FMU_DIR_VARIABLE}"
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    own = (Path(os.path.abspath(fmu_dir)) == build_fmus.DEFAULT_DEST or not os.path.lexists(fmu_dir)
           or build_fmus.built_here(fmu_dir))
    if build and own:
        try:
            build_fmus.ensure_built(fmu_dir, say)
        except OSError as e:
            raise ScenarioError([Problem(Location(option, None, str(fmu_dir)), f"cannot build the FMUs there: "
                                                                               f"{e.strerror or e}")]) from None
    return Catalog.from_folder(fmu_dir, option)


def load(path: str | Path, overrides: list[str] = (), fmu_dir: Path | None = None, build: bool = True,
         say: Callable[[str], None] = print) -> System:
    """Load, check and resolve a scenario.

    Parameters
    ----------
    path : str or Path
        The scenario file.
    overrides : list of str, optional
        ``--set`` changes as text (:func:`orchestrator.core.schema.load_scenario`).
    fmu_dir, build, say
        As :func:`catalog` takes them.

    Returns
    -------
    System

    Raises
    ------
    ~orchestrator.core.errors.ScenarioError
        Listing every problem of the file and the changes, each where it was written.
    """
    scenario = load_scenario(path, list(overrides))
    return resolve(scenario, catalog(fmu_dir, build, say))


def from_mapping(data, source: str = "<scenario>", fmu_dir: Path | None = None, build: bool = True,
                 say: Callable[[str], None] = print) -> System:
    """A system from a mapping with a scenario file's keys and values, checked as a file is.

    Parameters
    ----------
    data : Mapping
        The scenario's keys and values: numbers in SI, or quantities such as ``"10 in"``.
    source : str, optional
        Names it in the messages.
    fmu_dir, build, say : optional
        Where the component types come from, as for :func:`catalog`.

    Returns
    -------
    System
        Its :attr:`~orchestrator.core.system.System.scenario` has ``source`` as its path.

    Raises
    ------
    ~orchestrator.core.errors.ScenarioError
        Listing every problem, each at its key path in ``source``.
    """
    return resolve(scenario_from_mapping(data, source), catalog(fmu_dir, build, say))


def from_text(text: str, source: str = "<scenario>", fmu_dir: Path | None = None, build: bool = True,
              say: Callable[[str], None] = print) -> System:
    """A system from a scenario's YAML text, checked as a file is (with lines); ``source`` names it.
    The rest as :func:`from_mapping`."""
    return resolve(scenario_from_text(text, source), catalog(fmu_dir, build, say))


def backend(name: str = "fmu") -> Backend:
    """A new backend.

    Parameters
    ----------
    name : str, optional
        ``"fmu"`` (FMPy, the default) or ``"in-process"`` (``models`` directly).

    Returns
    -------
    Backend

    Raises
    ------
    ValueError
        For any other name.
    """
    if name == "fmu":
        from .fmu_backend import FmuBackend

        return FmuBackend()
    if name == "in-process":
        from .inprocess import InProcessBackend

        return InProcessBackend()
    raise ValueError(f"unknown backend {name!r} (backends: fmu, in-process)")


def simulate(system: System, backend_name: str = "fmu", progress: Callable[[float, float], None] | None = None,
             recorder=None) -> tuple[Prepared, Result]:
    """Set up, run and close one co-simulation of ``system``.

    Parameters
    ----------
    system : System
        The resolved scenario.
    backend_name : str, optional
        As :func:`backend` takes it.
    progress, recorder : optional
        As :func:`orchestrator.core.master.run` takes them.

    Returns
    -------
    prepared : Prepared
        The set-up (closed already: its instances are freed).
    result : Result
        The record.

    Raises
    ------
    ~orchestrator.core.errors.ScenarioError
        If the set-up rejects the system (a parameter, the step, ``max_steps``).
    ~orchestrator.core.errors.SimulationError
        If the run fails.
    """
    prepared = prepare(system, backend(backend_name))
    try:
        return prepared, run(prepared, progress, recorder)
    finally:
        prepared.close()
