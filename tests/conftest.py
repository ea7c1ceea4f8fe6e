"""Shared fixtures: the built FMUs, scenario files, and a seed-system scenario generator."""

from __future__ import annotations

import os
import shutil
import tempfile
import textwrap
from pathlib import Path

import pytest

import build_fmus
from orchestrator.core.output import alive

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
INCH = 0.0254
PSI = 6894.757293168361
SESSIONS = ROOT / "build" / "pytest"
"""Each test session's folders: ``<pid>`` (pytest's base folder) and ``<pid>-tmp`` (TMPDIR)."""
SHARED_VARIABLE = "SERVO_LINE_SHARED"
"""The environment variable that names the shared folder when it is not ``../shared``."""


def shared_folder() -> Path:
    """The folder of what the project uses but does not hold (``hosts/``: foreign FMI hosts,
    ``bench/``: the benchmark's measuring stick, ``seed/``: the thesis): the folder
    :data:`SHARED_VARIABLE` names, else ``shared`` beside the repository (absolute either way)."""
    given = os.environ.get(SHARED_VARIABLE)
    return Path(given).expanduser().resolve() if given else ROOT.parent / "shared"


SHARED = shared_folder()


def not_shared(path: Path) -> str | None:
    """Why a test that needs ``path`` of the shared folder skips: where it looked and what to do;
    None when ``path`` is there."""
    if path.exists():
        return None
    how = (f"{SHARED_VARIABLE}={os.environ[SHARED_VARIABLE]}" if os.environ.get(SHARED_VARIABLE)
           else f"the folder beside the repository; {SHARED_VARIABLE} is not set")
    return (f"{path} does not exist: the shared folder was looked for at {SHARED} ({how}). Clone the repository "
            f"beside the shared folder (so that ../shared holds hosts/, bench/ and seed/), or set "
            f"{SHARED_VARIABLE} to that folder")


def pytest_configure(config):
    """Nothing of a test session goes to the system's /tmp: pytest's folders go to
    build/pytest/<pid>, and everything the tests and the commands they start put in the temporary
    directory to build/pytest/<pid>-tmp, removed when the session ends. Sessions side by side do
    not touch each other's; the next session removes those of sessions that are gone."""
    SESSIONS.mkdir(parents=True, exist_ok=True)
    for entry in SESSIONS.iterdir():
        pid = entry.name.removesuffix("-tmp")
        if pid.isdigit() and not alive(int(pid)):
            shutil.rmtree(entry, ignore_errors=True)
    if config.option.basetemp is None:
        config.option.basetemp = str(SESSIONS / str(os.getpid()))
    scratch = SESSIONS / f"{os.getpid()}-tmp"
    scratch.mkdir(exist_ok=True)
    os.environ["TMPDIR"] = str(scratch)
    tempfile.tempdir = str(scratch)


def pytest_unconfigure(config):
    tempfile.tempdir = None
    shutil.rmtree(SESSIONS / f"{os.getpid()}-tmp", ignore_errors=True)


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    """``build/fmus``, built (once) if missing or older than the sources."""
    build_fmus.ensure_built(build_fmus.DEFAULT_DEST, say=lambda message: None)
    return build_fmus.DEFAULT_DEST


@pytest.fixture
def write_scenario(tmp_path):
    """Write a scenario text (dedented) to a file and return its path."""
    def write(text: str, name: str = "scenario.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip())
        return path
    return write


def seed_system(stop_time="0.3 s", signal="kind: step\n      amplitude: 5 mA", length="10 in", sections=4,
                step="auto", extra_record="") -> str:
    """The thesis's servo system as a scenario (Appendix E configuration, component defaults)."""
    return f"""\
description: seed system
stop_time: {stop_time}
step: {step}
components:
  signal:
    type: SignalSource
    parameters:
      {signal}
  valve: {{type: Servovalve}}
  line_a:
    type: Line
    parameters: {{length: {length}, sections: {sections}}}
  line_b:
    type: Line
    parameters: {{length: {length}, sections: {sections}}}
  cylinder: {{type: Cylinder}}
connections:
  - [signal.y, valve.i]
  - [valve.A, line_a.a]
  - [line_a.b, cylinder.A]
  - [cylinder.B, line_b.a]
  - [line_b.b, valve.B]
record: [valve.i, cylinder.v, cylinder.x, valve.A.p, cylinder.A.p, cylinder.B.p, valve.B.p{extra_record}]
"""


def line_alone(source: str, far_end: str, length="10 in", sections=4, stop_time="5 ms", friction="steady",
               diameter="0.25 in") -> str:
    """A line between two boundary sources (``source`` and ``far_end`` are component blocks)."""
    return f"""\
description: line alone
stop_time: {stop_time}
components:
  source: {source}
  line:
    type: Line
    parameters: {{length: {length}, diameter: {diameter}, sections: {sections}, friction: {friction}}}
  end: {far_end}
connections:
  - [source.port, line.a]
  - [line.b, end.port]
record: [source.port.p, source.port.q, end.port.p, end.port.q]
"""


def fmi_value(folder: Path, name: str, value):
    """A parameter value as the unzipped FMU ``folder`` takes it: a choice's name (``"steady"``)
    as its number (the FMU's vendor annotation lists them), anything else as it is."""
    from xml.etree import ElementTree

    from orchestrator.core.annotations import choices_in, metadata

    choices = choices_in(metadata(ElementTree.parse(Path(folder) / "modelDescription.xml").getroot()))
    return choices[name][value] if name in choices else value
