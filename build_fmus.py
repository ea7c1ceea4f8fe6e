"""Build every component FMU into ``build/fmus/`` with pythonfmu.

    python build_fmus.py [--dest DIR] [--force]

Each FMU packs its slave module, the shared slave base (``fmus/_component.py``) and the whole
``models`` package into its resources, so it runs wherever pythonfmu FMUs run (a Python FMI host
such as FMPy as is; another host with ``libpython`` preloaded, see the README), and a page,
``documentation/index.html``, generated from the declarations its model description comes from
(``fmus/_documentation.py``).

``build/fmus/manifest.json`` records a hash of the sources the FMUs were built from; the
orchestrator rebuilds when the sources no longer match (``ensure_built``).
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import importlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Callable, Iterator

ROOT = Path(__file__).resolve().parent
DEFAULT_DEST = ROOT / "build" / "fmus"
MANIFEST = "manifest.json"


def source_files() -> list[Path]:
    """The files the FMUs are built from, in a fixed order."""
    files = sorted((ROOT / "models").rglob("*.py")) + sorted((ROOT / "fmus").rglob("*.py"))
    return files + [Path(__file__).resolve()]


def sources_hash() -> str:
    """SHA-256 over the source files' paths and contents and the pythonfmu version."""
    import pythonfmu

    digest = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n".encode())
    for path in source_files():
        digest.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def expected_fmus(dest: Path = DEFAULT_DEST) -> list[Path]:
    """The FMU files a complete build leaves in ``dest``."""
    from fmus import SLAVES

    return [dest / f"{name}.fmu" for name in SLAVES]


def up_to_date(dest: Path = DEFAULT_DEST) -> bool:
    """Whether ``dest`` holds every FMU, built from the current sources."""
    try:
        manifest = json.loads((dest / MANIFEST).read_text())
    except (OSError, ValueError):
        return False
    return manifest.get("sources") == sources_hash() and all(p.is_file() for p in expected_fmus(dest))


@contextlib.contextmanager
def _locked(dest: Path) -> Iterator[None]:
    """Serialise builds into ``dest`` across processes (parallel sweeps start at once)."""
    dest.mkdir(parents=True, exist_ok=True)
    with open(dest / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def build_all(dest: Path = DEFAULT_DEST, say: Callable[[str], None] = print) -> list[Path]:
    """Build every FMU into ``dest`` (replacing what is there) and write the manifest."""
    from pythonfmu.builder import FmuBuilder

    from fmus import SLAVES
    from fmus._documentation import index_html

    dest = Path(dest)
    # Named as orchestrator.output.temporary_folder names its folders, so that the folder of a
    # build that was killed is recognised and removed by the next command.
    with _locked(dest), tempfile.TemporaryDirectory(prefix=f"servo-line-{os.getpid()}-build-") as tmp:
        # Hashed before anything is read: sources edited during the build leave the manifest stale.
        sources = sources_hash()
        stage = Path(tmp)
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
        shutil.copytree(ROOT / "models", stage / "models", ignore=ignore)
        (stage / "fmus").mkdir()
        for name in ("__init__.py", "_component.py"):
            shutil.copy2(ROOT / "fmus" / name, stage / "fmus" / name)
        if str(ROOT) not in sys.path:
            sys.path.insert(0, str(ROOT))
        built = []
        for name, module in SLAVES.items():
            documentation = stage / "documentation" / name
            documentation.mkdir(parents=True)
            slave_class = getattr(importlib.import_module(f"fmus.{module}"), name)
            (documentation / "index.html").write_text(index_html(slave_class), encoding="utf-8")
            fmu = FmuBuilder.build_FMU(ROOT / "fmus" / f"{module}.py", dest=stage / "out",
                                       project_files=[stage / "models", stage / "fmus"],
                                       documentation_folder=documentation)
            target = dest / f"{name}.fmu"
            shutil.move(str(fmu), target)
            built.append(target)
            say(f"built {target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}")
        (dest / MANIFEST).write_text(json.dumps({"sources": sources, "fmus": sorted(p.name for p in built)},
                                                indent=2) + "\n")
    return built


def ensure_built(dest: Path = DEFAULT_DEST, say: Callable[[str], None] = print) -> bool:
    """Build the FMUs if they are missing or older than the sources; return whether it built."""
    if up_to_date(dest):
        return False
    say(f"FMUs in {dest} are missing or older than the sources: building them")
    build_all(dest, say)
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dest", type=Path, default=DEFAULT_DEST, help="output folder (default: build/fmus)")
    parser.add_argument("--force", action="store_true", help="rebuild even if the FMUs are up to date")
    args = parser.parse_args(argv)
    if not args.force and up_to_date(args.dest):
        print(f"FMUs in {args.dest} are up to date")
        return 0
    build_all(args.dest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
