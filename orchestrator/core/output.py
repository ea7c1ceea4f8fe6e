"""Result folders that never destroy what this tool did not write, and temporary folders that go.

Every command that writes results (``run``, ``identify``, ``sweep``, ``tune``, ``compare``,
``vss-check``, ``line-study``) claims its ``--out`` folder with :func:`claim` before it simulates:

- ``--out`` must name a folder that does not exist, an empty folder, or a folder that holds an
  earlier result of this tool and nothing else. An earlier result is recognised by its marker,
  :data:`MARKER`, which lists every file the tool wrote there with its size; a result of an
  earlier version without the marker by its ``run.json`` (``sweep.json``, ...) and file names. A folder holding any
  other file (a user's ``notes.txt``), a file, a symbolic link or the folder one is in is
  refused (exit 2), and so is a folder that cannot be written, before anything runs.
- The result is written into a hidden folder beside the target,
  ``.NAME.incomplete-PID``, and put in place when complete: renamed, or exchanged atomically
  with the earlier result (Linux ``renameat2(RENAME_EXCHANGE)``), which is then removed. At
  every moment ``NAME`` holds the earlier result or the new one, whole.
- A run that fails or is interrupted removes its hidden folder (and the parent folders it
  created); the leftovers of a run that was killed (SIGKILL) are recognised by name, marker and
  a process id that no longer runs, and removed by the next claim of the same place.

Temporary folders (:func:`temporary_folder`) are named ``servo-line-PID-...`` in the system's
temporary directory; :func:`remove_stale_temporary` removes those of processes that no longer
run (a killed run's unzipped FMUs), and each command calls it when it starts.
"""

from __future__ import annotations

import contextlib
import ctypes
import datetime
import errno
import json
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from .errors import Location, Problem, ScenarioError

MARKER = ".servo-line-result.json"
"""The file in every result folder that says this tool wrote it, and what it wrote."""
TOOL = "servo-line orchestrate"
LEGACY_FILES = {
    "results.csv", "run.json", "plot.png", "frequency_response.csv", "identified.json", "estimation_history.csv",
    "bode.png", "estimation.png", "linear_vs_cosim.png", "vss_check.json", "phase.png", "sweep.csv", "sweep.json",
    "sweep.png", "compare.csv", "compare.json", "compare.png", "gains.json", "history.csv", "reaction.png",
    "tune.png", "line_study.json", "line_study.csv", "line_study.png",
}
"""The files a result of a version before the marker could hold, at any depth (a sweep's points,
a comparison's cases)."""
LEGACY_IDENTITY = {"run.json": {"scenario", "steps", "versions"}, "sweep.json": {"scenario", "axes", "points"},
                   "compare.json": {"variable", "cases"}, "gains.json": {"controller", "method"},
                   "line_study.json": {"study", "methods"}}
"""A file that says the folder is such a result, and the keys its JSON has."""
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<kind>incomplete|old)-(?P<pid>\d+)$")
TEMPORARY_PREFIX = "servo-line-"
_TEMPORARY = re.compile(rf"^{re.escape(TEMPORARY_PREFIX)}(?P<pid>\d+)-")


NAME_BYTES = 200
"""The longest name (in UTF-8 bytes) a case, point or instance may give a file or folder: the file
system takes 255, and the hidden work folders add their prefix and suffix to it."""


def name_problem(name) -> str | None:
    """Why ``name`` cannot become a file or folder name inside a result, or ``None`` if it can.

    A name is refused if it is empty, ``.`` or ``..``, holds a path separator (``/``, ``\\``), a
    control character or a NUL, starts with a dot (the tool's hidden work folders do), or is longer
    than :data:`NAME_BYTES` bytes in UTF-8.

    Parameters
    ----------
    name : object
        The name as written (a case's label, a sweep point's, an instance's).

    Returns
    -------
    str or None
        The reason, phrased to follow the name in a message (``"holds a '/'"``).
    """
    if not isinstance(name, str) or not name.strip():
        return "is empty; a name becomes a folder name and needs a visible character"
    if name in (".", ".."):
        return f"is {name!r}, which names a folder outside the result; choose another name"
    for bad in ("/", "\\"):
        if bad in name:
            return f"holds a {bad!r}, which would make it a path outside its folder; choose a name without it"
    control = next((c for c in name if ord(c) < 32 or ord(c) == 127), None)
    if control is not None:
        return f"holds the control character {control!r}; names become file names and must be printable"
    if name.startswith("."):
        return "starts with a '.', as the tool's hidden work folders do; choose a name that does not"
    size = len(name.encode("utf-8", "surrogatepass"))
    if size > NAME_BYTES:
        return f"is {size} bytes long; a name becomes a folder name and may be at most {NAME_BYTES} bytes"
    return None


def _problem(option: str, path: Path, message: str) -> ScenarioError:
    return ScenarioError([Problem(Location(option, None, str(path)), message)])


def alive(pid: int) -> bool:
    """Whether process ``pid`` runs (on this machine); a process of another user counts."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_marker(folder: Path) -> dict | None:
    try:
        data = json.loads((folder / MARKER).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("tool") == TOOL else None


def _files(folder: Path) -> dict[str, int]:
    """Every file under ``folder`` (relative path -> size), and every empty folder (``"a/b/"``
    -> -1), which this tool never leaves."""
    found = {}
    for root, dirs, names in os.walk(folder):
        for name in names:
            path = Path(root) / name
            found[str(path.relative_to(folder))] = path.lstat().st_size
        if not dirs and not names and Path(root) != Path(folder):
            found[f"{Path(root).relative_to(folder)}/"] = -1
    return found


def foreign_files(folder: Path) -> list[str]:
    """The files in ``folder`` that this tool did not write there (or that changed since): all of
    them unless the folder is an earlier result of this tool.

    Returns
    -------
    list of str
        Relative paths, sorted (an empty folder as ``"a/b/"``); empty: the folder may be replaced.
    """
    present = _files(folder)
    present.pop(MARKER, None)
    marker = _read_marker(folder)
    if marker is not None:
        written = marker.get("files", {})
        return sorted(f for f, size in present.items() if written.get(f) != size)
    if present and not _legacy_result(folder, present):
        return sorted(present)
    return []


def _legacy_result(folder: Path, present: dict[str, int]) -> bool:
    """A result written before the marker existed: a top-level file of :data:`LEGACY_IDENTITY`
    whose JSON has its keys, and nothing but :data:`LEGACY_FILES`."""
    if not all(Path(f).name in LEGACY_FILES for f in present):
        return False
    for name, keys in LEGACY_IDENTITY.items():
        try:
            data = json.loads((folder / name).read_text())
        except (OSError, ValueError):
            continue
        if isinstance(data, dict) and keys <= set(data):
            return True
    return False


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); ``False`` where that is not available."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    if ctypes.get_errno() in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(ctypes.get_errno(), os.strerror(ctypes.get_errno()), str(a))


def remove_leftovers(target: Path) -> list[Path]:
    """Remove the hidden folders that killed runs into ``target`` left beside it; an earlier
    result set aside by a run killed while it replaced it is put back.

    Returns
    -------
    list of Path
        What was removed (folders of processes that no longer run only; not what was put back).
    """
    removed = []
    try:
        entries = list(target.parent.iterdir())
    except OSError:
        return removed
    for entry in entries:
        m = _LEFTOVER.match(entry.name)
        if not m or m["name"] != target.name or alive(int(m["pid"])) or not entry.is_dir() or entry.is_symlink():
            continue
        if m["kind"] == "old" and not target.exists() and not target.is_symlink():
            entry.rename(target)  # the earlier result, set aside when a run was killed replacing it
            continue
        if m["kind"] == "incomplete" and _read_marker(entry) is None:
            continue  # not one of ours
        shutil.rmtree(entry, ignore_errors=True)
        removed.append(entry)
    return removed


@dataclass
class ResultFolder:
    """A claimed ``--out`` folder: write into :attr:`path`, then :meth:`commit`.

    As a context manager: committed when the block ends (unless it was already), discarded if it raises.

    Attributes
    ----------
    target : Path
        Where the result goes (absolute).
    command : str
        The command that writes it, for the marker.
    committed : Path or None
        Where the result went, once committed.
    """

    target: Path
    command: str
    path: Path
    """The hidden folder being written."""
    created: list[Path] = field(default_factory=list)
    """Parent folders this claim created (removed again if nothing is committed)."""
    committed: Path | None = None

    def commit(self) -> Path:
        """Write the marker and put the result in place (see the module docstring).

        Returns
        -------
        Path
            :attr:`target`, or ``NAME.new`` (``NAME.new2``, ...) beside it if other files appeared there.
        """
        self._write_marker()
        target = self.target
        if target.is_symlink() or target.exists():
            foreign = foreign_files(target) if target.is_dir() and not target.is_symlink() else [target.name]
            if foreign:  # something appeared there while we ran: keep both, say where ours went
                target = _free_name(target.with_name(f"{target.name}.new"))
                self.path.rename(target)
                self.committed = target
                return target
            if not any(target.iterdir()):
                target.rmdir()
                self.path.rename(target)
            elif _exchange(self.path, target):
                shutil.rmtree(self.path, ignore_errors=True)  # the earlier result, now at our old name
            else:
                old = target.with_name(f".{target.name}.old-{os.getpid()}")
                target.rename(old)
                self.path.rename(target)
                shutil.rmtree(old, ignore_errors=True)
        else:
            self.path.rename(target)
        self.committed = target
        return target

    def discard(self) -> None:
        """Remove everything this claim wrote."""
        shutil.rmtree(self.path, ignore_errors=True)
        for folder in reversed(self.created):
            with contextlib.suppress(OSError):
                folder.rmdir()

    def _write_marker(self) -> None:
        files = _files(self.path)
        files.pop(MARKER, None)
        (self.path / MARKER).write_text(json.dumps({
            "tool": TOOL, "command": self.command,
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "files": files}, indent=1) + "\n")

    def __enter__(self) -> "ResultFolder":
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None and self.committed is None:
            self.commit()
        elif kind is not None:
            self.discard()


def _free_name(path: Path) -> Path:
    candidate, n = path, 1
    while candidate.exists() or candidate.is_symlink():
        n += 1
        candidate = path.with_name(f"{path.name}{n}")
    return candidate


def check_target(target: Path, option: str = "--out") -> Path:
    """``target`` as an absolute path, if a result may be written there.

    Parameters
    ----------
    target : Path
        The folder as given.
    option : str, optional
        The option that gave it, for the messages.

    Raises
    ------
    ScenarioError
        Located at ``option``: a symbolic link, a file, the current folder or one holding it, the
        root, or a folder with files this tool did not write.
    """
    shown = Path(target)
    target = Path(os.path.abspath(target))
    if target.is_symlink():
        raise _problem(option, shown, "is a symbolic link; give the folder itself")
    if target.exists() and not target.is_dir():
        raise _problem(option, shown, "exists and is not a folder: --out names a folder for the results, and this "
                                      "tool does not replace files")
    cwd = Path(os.getcwd())
    if target == cwd or target in cwd.parents:
        raise _problem(option, shown, "is the folder you are in (or holds it); name a folder for the results, "
                                      "e.g. --out results/NAME")
    if target.parent == target:
        raise _problem(option, shown, "is the root folder; name a folder for the results")
    if target.is_dir():
        foreign = foreign_files(target)
        if foreign:
            listed = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
            raise _problem(option, shown, f"holds files this tool did not write ({listed}); it replaces only a "
                                          f"folder holding an earlier result of its own: give a new or empty "
                                          f"folder, or move those files away")
    return target


def claim(target: Path, command: str, option: str = "--out") -> ResultFolder:
    """Claim ``target`` for a result of ``command``: check it (:func:`check_target`), clean up
    after killed runs and create the hidden folder the result is written into.

    Parameters
    ----------
    target, command, option
        ``target`` and ``option`` as :func:`check_target` takes them; ``command`` is the command
        writing the result (``"run"``), for the marker.

    Returns
    -------
    ResultFolder
        Its :attr:`~ResultFolder.path` is the hidden folder, with a marker saying it is incomplete.

    Raises
    ------
    ~orchestrator.core.errors.ScenarioError
        Located at ``option`` (exit 2), if that cannot be done; parent folders it made are removed.
    """
    shown = Path(target)
    target = check_target(target, option)
    created = []
    for parent in reversed(target.parents):
        if not parent.exists():
            try:
                parent.mkdir()
            except OSError as e:
                for folder in reversed(created):
                    with contextlib.suppress(OSError):
                        folder.rmdir()
                raise _problem(option, shown, f"cannot create the folder {parent}: {e.strerror or e}") from None
            created.append(parent)
    remove_leftovers(target)
    work = target.with_name(f".{target.name}.incomplete-{os.getpid()}")
    try:
        if work.exists():
            shutil.rmtree(work)
        work.mkdir()
        (work / MARKER).write_text(json.dumps({"tool": TOOL, "command": command, "incomplete": True}) + "\n")
    except OSError as e:
        shutil.rmtree(work, ignore_errors=True)
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise _problem(option, shown, f"cannot write into {target.parent}: {e.strerror or e}") from None
    return ResultFolder(target, command, work, created)


@contextlib.contextmanager
def subfolder(path: Path) -> Iterator[Path]:
    """A folder inside a claimed result (a sweep's point) that appears whole or not at all.

    Yields
    ------
    Path
        ``.NAME.partial`` beside ``path``: renamed to ``path`` (replacing it) at the end, removed if it raises.
    """
    path = Path(path)
    work = path.with_name(f".{path.name}.partial")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        yield work
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    if path.exists():
        shutil.rmtree(path)
    work.rename(path)


def temporary_folder(purpose: str) -> Path:
    """A new folder ``servo-line-PID-PURPOSE-...`` (``purpose``: ``"fmus"``) in the system's temporary
    directory, named after this process so that :func:`remove_stale_temporary` can tell when it is left over."""
    return Path(tempfile.mkdtemp(prefix=f"{TEMPORARY_PREFIX}{os.getpid()}-{purpose}-"))


def remove_stale_temporary() -> list[Path]:
    """Remove the temporary folders of processes that no longer run; return them."""
    removed = []
    root = Path(tempfile.gettempdir())
    try:
        entries = list(root.iterdir())
    except OSError:
        return removed
    for entry in entries:
        m = _TEMPORARY.match(entry.name)
        if m and not alive(int(m["pid"])) and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed
