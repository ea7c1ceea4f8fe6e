"""How this tool proves that a folder is its own before it replaces or removes anything there.

Every folder the tool writes and may later replace or remove carries a marker file:

- a result folder (``--out``) carries :data:`MARKER`, which lists every file the tool wrote there
  with its size and SHA-256, and the folder's own identity (device and inode);
- a temporary folder (``servo-line-PID-...`` in the system's temporary directory) carries
  :data:`TEMPORARY_MARKER`, with the process that made it and the folder's identity.

A marker is trusted only if it is of this tool and this format and names the folder it lies in
by its identity: a folder renamed in place keeps it (the tool commits a result by renaming), a
copied folder (``cp -r``), a folder moved to another file system and a marker written by hand do
not. An untrusted marker proves nothing, so such a folder counts as the user's.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Iterator

MARKER = ".servo-line-result.json"
"""The file in every result folder that says this tool wrote it, and what it wrote."""
TEMPORARY_MARKER = ".servo-line-temporary.json"
"""The file in every temporary folder of this tool."""
TOOL = "servo-line orchestrate"
FORMAT = 2
"""The markers' format; markers of another format (or none) are not trusted."""
TEMPORARY_PREFIX = "servo-line-"
MARKER_BYTES = 64 * 2**20
"""A marker larger than this is not read (it is not one of ours)."""


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (on this machine); a process of another user counts."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def identity(path: Path) -> dict[str, int]:
    """The folder's identity, ``{"device": st_dev, "inode": st_ino}`` (not following a symbolic link)."""
    st = os.lstat(path)
    return {"device": st.st_dev, "inode": st.st_ino}


def checksum(path: Path) -> str:
    """The SHA-256 of the file ``path``, in hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(2**20), b""):
            digest.update(block)
    return digest.hexdigest()


def _walk(folder: Path) -> dict[str, os.stat_result | None]:
    """Every entry under ``folder`` but its :data:`MARKER`, by relative path, with its ``lstat``;
    an empty folder as ``"a/b/"`` with ``None``. A symbolic link to a folder is an entry, not followed."""
    found = {}
    for root, dirs, names in os.walk(folder):
        for name in names + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
            path = Path(root) / name
            relative = str(path.relative_to(folder))
            if relative != MARKER:
                found[relative] = path.lstat()
        if not dirs and not names and Path(root) != Path(folder):
            found[f"{Path(root).relative_to(folder)}/"] = None
    return found


def inventory(folder: Path) -> dict[str, dict]:
    """What a marker lists: every regular file under ``folder`` as ``{"size", "sha256"}``. Anything
    else (an empty folder, a symbolic link, a FIFO) is never listed: this tool writes none."""
    return {name: {"size": st.st_size, "sha256": checksum(Path(folder) / name)}
            for name, st in _walk(folder).items() if st is not None and stat.S_ISREG(st.st_mode)}


def write_marker(folder: Path, command: str, incomplete: bool = False) -> None:
    """Write the result marker of ``folder``: its identity and, unless ``incomplete``, every file in it."""
    data = {"tool": TOOL, "format": FORMAT, "command": command,
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "folder": identity(folder), "incomplete": incomplete, "files": {} if incomplete else inventory(folder)}
    (Path(folder) / MARKER).write_text(json.dumps(data, indent=1) + "\n")


def _read(path: Path) -> dict | None:
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode) or os.lstat(path).st_size > MARKER_BYTES:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def trusted_marker(folder: Path) -> dict | None:
    """The result marker of ``folder`` if it is trusted (see the module docstring), else ``None``."""
    data = _read(Path(folder) / MARKER)
    try:
        if (data is None or data.get("tool") != TOOL or data.get("format") != FORMAT
                or data.get("folder") != identity(folder) or not isinstance(data.get("files"), dict)):
            return None
    except OSError:
        return None
    return data


def marker_is_foreign(folder: Path) -> bool:
    """Whether ``folder`` holds a :data:`MARKER` that is not trusted (a copy, a look-alike)."""
    return os.path.lexists(Path(folder) / MARKER) and trusted_marker(folder) is None


def foreign_files(folder: Path) -> tuple[list[str], list[str]]:
    """The entries of ``folder`` that stop the tool from replacing it.

    Returns
    -------
    unknown : list of str
        Entries the trusted marker does not list (all of them without a trusted marker), sorted;
        an empty folder as ``"a/b/"``.
    changed : list of str
        Files the marker lists whose size or SHA-256 changed since the tool wrote them, sorted.
        Both empty: the folder holds an unchanged result of this tool, or nothing.
    """
    marker = trusted_marker(folder)
    written = marker["files"] if marker is not None and not marker.get("incomplete") else {}
    unknown, changed = [], []
    for name, st in _walk(folder).items():
        recorded = written.get(name)
        if st is None or not stat.S_ISREG(st.st_mode) or not isinstance(recorded, dict):
            unknown.append(name)
        elif recorded.get("size") != st.st_size or recorded.get("sha256") != checksum(Path(folder) / name):
            changed.append(name)
    if marker is None and os.path.lexists(Path(folder) / MARKER):
        unknown.append(MARKER)
    return sorted(unknown), sorted(changed)


def temporary_folder(purpose: str) -> Path:
    """A new folder ``servo-line-PID-PURPOSE-...`` (``purpose``: ``"fmus"``) in the system's temporary
    directory, with its :data:`TEMPORARY_MARKER`, so that :func:`remove_stale_temporary` can tell
    when it is a killed run's."""
    folder = Path(tempfile.mkdtemp(prefix=f"{TEMPORARY_PREFIX}{os.getpid()}-{purpose}-"))
    (folder / TEMPORARY_MARKER).write_text(json.dumps({"tool": TOOL, "format": FORMAT, "pid": os.getpid(),
                                                       "folder": identity(folder)}) + "\n")
    return folder


@contextlib.contextmanager
def temporary(purpose: str) -> Iterator[Path]:
    """:func:`temporary_folder` as a context manager: removed when the block ends."""
    folder = temporary_folder(purpose)
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def remove_stale_temporary() -> list[Path]:
    """Remove the temporary folders of processes that no longer run, proven this tool's by their
    marker (:func:`stale_temporary`); return them."""
    removed = []
    root = Path(tempfile.gettempdir())
    try:
        entries = list(root.iterdir())
    except OSError:
        return removed
    for entry in entries:
        if stale_temporary(entry):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def stale_temporary(entry: Path) -> bool:
    """Whether ``entry`` is a temporary folder of this tool whose process no longer runs: its name,
    its trusted :data:`TEMPORARY_MARKER` and a dead process."""
    name = entry.name
    if not name.startswith(TEMPORARY_PREFIX):
        return False
    pid = name[len(TEMPORARY_PREFIX):].partition("-")[0]
    if not pid.isdigit() or alive(int(pid)):
        return False
    try:
        if not stat.S_ISDIR(os.lstat(entry).st_mode):
            return False
        data = _read(entry / TEMPORARY_MARKER)
        return (data is not None and data.get("tool") == TOOL and data.get("format") == FORMAT
                and data.get("pid") == int(pid) and data.get("folder") == identity(entry))
    except OSError:
        return False
