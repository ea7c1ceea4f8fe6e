"""The file an export writes (``-o``): replaced only if it is this tool's own, unchanged, and put
in place whole.

An export (an SSP package, a container FMU) is a zip archive; its last entry,
:data:`MARKER_NAME`, names the file by its identity (device and inode, which the rename into
place keeps) and lists every other entry's CRC-32 and size. :func:`written_here` trusts only
such a marker for the file it lies in, with every entry as it lists it: a file the user wrote,
a copy, or an export opened and saved by another tool is theirs, and :func:`checked_output`
refuses to replace it.
"""

from __future__ import annotations

import glob
import json
import os
import zipfile
from pathlib import Path
from typing import Callable

from ..core.errors import Location, Problem, ScenarioError
from ..core.ownership import FORMAT, MARKER_BYTES, TOOL, alive, identity

MARKER_NAME = "resources/servo-line-export.json"
"""The entry of every export that says this tool wrote it, and what it wrote."""


def _entries(z: zipfile.ZipFile) -> dict[str, list[int]]:
    return {i.filename: [i.CRC, i.file_size] for i in z.infolist() if i.filename != MARKER_NAME}


def stamp(z: zipfile.ZipFile, target: Path) -> None:
    """Write the marker into the archive ``z`` being written to the file ``target``, last."""
    z.writestr(MARKER_NAME, json.dumps({"tool": TOOL, "format": FORMAT, "file": identity(target),
                                        "entries": _entries(z)}) + "\n")


def written_here(path: Path) -> bool:
    """Whether the file ``path`` is an export of this tool, unchanged since (see the module docstring)."""
    try:
        with zipfile.ZipFile(path) as z:
            info = z.getinfo(MARKER_NAME)
            if info.file_size > MARKER_BYTES:
                return False
            marker = json.loads(z.read(info))
            return (isinstance(marker, dict) and marker.get("tool") == TOOL and marker.get("format") == FORMAT
                    and marker.get("file") == identity(path) and marker.get("entries") == _entries(z))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, RuntimeError, EOFError):
        return False


def checked_output(path: Path, suffix: str, what: str) -> Path:
    """``path`` for ``-o``, if it names a file ending in ``suffix`` that may be written: a new
    one, or an earlier export of this tool, unchanged (never a file it did not write)."""
    path = Path(path)
    where = Location("-o", None, str(path))
    if path.suffix != suffix:
        raise ScenarioError([Problem(where, f"{what}'s name must end in {suffix}")])
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise ScenarioError([Problem(where, "exists and is not a file")])
    if path.exists() and not written_here(path):
        raise ScenarioError([Problem(where, "exists and was not written by this tool (or was changed since), which "
                                            "replaces only its own exports: give another name, or move that file "
                                            "away")])
    try:
        remove_stale_partials(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        _partial(path).touch()
        _partial(path).unlink()
    except OSError as e:
        raise ScenarioError([Problem(where, f"cannot write into {path.parent}: {e.strerror or e}")]) from None
    return path


def _partial(path: Path) -> Path:
    return path.with_name(f".{path.name}.partial-{os.getpid()}")


def remove_stale_partials(path: Path) -> None:
    """Remove what killed exports to ``path`` left beside it (files of this tool's name and
    marker, of processes that no longer run)."""
    for entry in path.parent.glob(f".{glob.escape(path.name)}.partial-*"):
        pid = entry.name.rpartition("-")[2]
        if pid.isdigit() and not alive(int(pid)) and entry.is_file() and not entry.is_symlink() \
                and _ours_or_empty(entry):
            entry.unlink(missing_ok=True)


def _ours_or_empty(entry: Path) -> bool:
    """A partial export: empty (killed before it wrote), or a zip archive with our marker's tool."""
    if entry.stat().st_size == 0:
        return True
    try:
        with zipfile.ZipFile(entry) as z:
            return json.loads(z.read(MARKER_NAME)).get("tool") == TOOL
    except (OSError, ValueError, KeyError, AttributeError, zipfile.BadZipFile, RuntimeError, EOFError):
        return False


def write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    """``write`` a file beside ``path``, then put it in its place: a failed export leaves no file
    that looks finished and keeps an earlier one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = _partial(path)
    try:
        write(partial)
        partial.replace(path)
    except OSError as e:
        partial.unlink(missing_ok=True)
        raise ScenarioError([Problem(Location("-o", None, str(path)), f"cannot write it: {e.strerror or e}")])
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
