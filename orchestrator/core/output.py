"""Result folders that never destroy what this tool did not write, and temporary folders that go.

Every command that writes results (``run``, ``identify``, ``sweep``, ``tune``, ``compare``,
``vss-check``, ``line-study``) claims its ``--out`` folder with :func:`claim` before it simulates:

- ``--out`` must name a folder that does not exist, an empty folder, or a folder that holds an
  earlier result of this tool, unchanged, and nothing else. An earlier result is recognised by
  its marker (:mod:`orchestrator.core.ownership`), which lists every file the tool wrote there
  with its size and SHA-256 and names the folder by its identity. A folder holding any other file
  (a user's ``notes.txt``), a file of ours that was edited since (even to the same size), a marker
  that is not trusted (copied, written by hand), a file, a symbolic link or the folder one is in is
  refused (exit 2), and so is a folder that cannot be written, before anything runs.
- The result is written into a hidden folder beside the target,
  ``.NAME.incomplete-PID``, and put in place when complete: renamed, or exchanged atomically
  with the earlier result (Linux ``renameat2(RENAME_EXCHANGE)``), which is then removed. At
  every moment ``NAME`` holds the earlier result or the new one, whole.
- A run that fails or is interrupted removes its hidden folder (and the parent folders it
  created); the leftovers of a run that was killed (SIGKILL) are removed by the next claim of the
  same place only when their trusted marker proves them the tool's and their process no longer runs.

Names that become file or folder names inside a result (a comparison's cases, instances) are
checked by :func:`name_problem`.

Temporary folders (:func:`temporary_folder`) are named ``servo-line-PID-...`` in the system's
temporary directory and carry a marker; :func:`remove_stale_temporary` removes those of
processes that no longer run (a killed run's unzipped FMUs), and each command calls it when it starts.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from .errors import Location, Problem, ScenarioError
from .ownership import MARKER, alive, foreign_files, marker_is_foreign, trusted_marker, write_marker
from .ownership import TOOL, remove_stale_temporary, temporary, temporary_folder  # noqa: F401 - for the commands

_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.(?P<kind>incomplete|old)-(?P<pid>\d+)$")
WORK_SUFFIX_BYTES = len(".incomplete-") + 1 + 10
"""What the hidden work folder's name adds to a result folder's name (a dot, the suffix, a pid)."""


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
    result set aside by a run killed while it replaced it is put back. Only folders whose trusted
    marker proves them this tool's, of processes that no longer run, are touched.

    Returns
    -------
    list of Path
        What was removed (not what was put back).
    """
    removed = []
    try:
        entries = list(target.parent.iterdir())
    except OSError:
        return removed
    for entry in entries:
        m = _LEFTOVER.match(entry.name)
        if not m or m["name"] != target.name or alive(int(m["pid"])):
            continue
        marker = trusted_marker(entry)
        if marker is None or bool(marker.get("incomplete")) != (m["kind"] == "incomplete"):
            continue  # not one of ours
        if m["kind"] == "old":
            if not os.path.lexists(target):
                entry.rename(target)  # the earlier result, set aside when a run was killed replacing it
            continue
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
        write_marker(self.path, self.command)
        target = self.target
        if target.is_symlink() or target.exists():
            replaceable = target.is_dir() and not target.is_symlink() and foreign_files(target) == ([], [])
            if not replaceable:  # something appeared or changed there while we ran: keep both, say where ours went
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

    def __enter__(self) -> "ResultFolder":
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None and self.committed is None:
            self.commit()
        elif kind is not None:
            self.discard()


def _free_name(path: Path) -> Path:
    candidate, n = path, 1
    while os.path.lexists(candidate):
        n += 1
        candidate = path.with_name(f"{path.name}{n}")
    return candidate


def _listed(names: list[str]) -> str:
    return ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")


def refusal(folder: Path) -> str | None:
    """Why ``folder`` (an existing folder) may not be replaced by a result, or ``None`` if it may."""
    unknown, changed = foreign_files(folder)
    if not unknown and not changed:
        return None
    said = []
    if marker_is_foreign(folder):
        said.append(f"its {MARKER} does not prove it a result of this tool (it names another folder, was edited, "
                    f"or is of an earlier version)")
        unknown = [n for n in unknown if n != MARKER]
    if unknown:
        said.append(f"holds files this tool did not write ({_listed(unknown)})")
    if changed:
        said.append(f"holds files changed since this tool wrote them ({_listed(changed)})")
    return ("; ".join(said) + "; it replaces only an unchanged earlier result of its own: give a new or empty "
            "folder, or move those files away (or the whole folder, to keep it)")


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
        root, a name too long for the file system, or a folder with files this tool did not write
        or that changed since it wrote them.
    """
    shown = Path(target)
    try:
        return _checked_target(shown, option)
    except OSError as e:
        raise _problem(option, shown, f"cannot be used: {e.strerror or e}") from None


def _checked_target(shown: Path, option: str) -> Path:
    target = Path(os.path.abspath(shown))
    if target.parent == target:
        raise _problem(option, shown, "is the root folder; name a folder for the results")
    longest = _name_max(target.parent)
    if len(os.fsencode(target.name)) + WORK_SUFFIX_BYTES > longest:
        raise _problem(option, shown, f"has a name of {len(os.fsencode(target.name))} bytes; the file system takes "
                                      f"{longest}, and this tool writes .NAME.incomplete-PID beside it: at most "
                                      f"{longest - WORK_SUFFIX_BYTES} bytes")
    if target.is_symlink():
        raise _problem(option, shown, "is a symbolic link; give the folder itself")
    if target.exists() and not target.is_dir():
        raise _problem(option, shown, "exists and is not a folder: --out names a folder for the results, and this "
                                      "tool does not replace files")
    cwd = Path(os.getcwd())
    if target == cwd or target in cwd.parents:
        raise _problem(option, shown, "is the folder you are in (or holds it); name a folder for the results, "
                                      "e.g. --out results/NAME")
    if target.is_dir():
        why = refusal(target)
        if why:
            raise _problem(option, shown, why)
    return target


def _name_max(folder: Path) -> int:
    """The longest file name the file system at (or above) ``folder`` takes, in bytes (255 where unknown)."""
    for candidate in (folder, *folder.parents):
        try:
            return os.pathconf(candidate, "PC_NAME_MAX")
        except (OSError, ValueError):
            continue
    return 255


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

    def undo():
        for folder in reversed(created):
            with contextlib.suppress(OSError):
                folder.rmdir()

    for parent in reversed(target.parents):
        if not parent.exists():
            try:
                parent.mkdir()
            except OSError as e:
                undo()
                raise _problem(option, shown, f"cannot create the folder {parent}: {e.strerror or e}") from None
            created.append(parent)
    remove_leftovers(target)
    work = target.with_name(f".{target.name}.incomplete-{os.getpid()}")
    if os.path.lexists(work):
        if trusted_marker(work) is None:  # a folder named like ours, not ours: leave it
            undo()
            raise _problem(option, shown, f"{work} exists and is not this tool's work folder; move it away")
        shutil.rmtree(work)  # this process's own, of an earlier claim
    try:
        work.mkdir()
        write_marker(work, command, incomplete=True)
    except OSError as e:
        shutil.rmtree(work, ignore_errors=True)
        undo()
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
