"""Build every component FMU into ``build/fmus/`` with pythonfmu.

    python build_fmus.py [--dest DIR] [--force]

Each FMU packs its slave module, the shared slave base (``fmus/_component.py`` and
``fmus/_model_description.py``, which completes its model description) and the whole
``models`` package into its resources, and a page, ``documentation/index.html``, generated from
the declarations its model description comes from (``fmus/_documentation.py``).

The project's binary imports them as one package of the build, ``resources/servo_line_<hash>``
(:func:`stage_package`): ``models``, ``fmus`` (every slave) and ``pythonfmu`` as its subpackages,
their imports of each other renamed here, once, named by the first digits of the sources' hash,
with their bytecode for this Python. The FMUs of one build hold the same package, so a process
imports it once for all of them, with Python's own import and nothing to compile; another
build's FMUs and a host's own ``models``, ``fmus`` or ``pythonfmu`` are other names.
``resources/servo-line-slave.txt`` names the FMU's slave module in it. pythonfmu's own binary
(Windows, or a build without a C compiler) imports the files beside it, as pythonfmu lays them out.

Its Linux binary is the project's own (``fmus/native/servo_fmi2.c``, C99, compiled here with the
system's C compiler, ``$CC`` or ``cc``): it loads a Python itself, the one recorded in
``resources/servo-line-python.txt`` (this interpreter: its libpython, home and the site-packages
holding numpy and scipy) or the one ``$SERVO_LINE_PYTHON`` names, so that any FMI host runs the
FMU with nothing set. Without a C compiler the FMUs keep pythonfmu's binary, which loads only in
a Python host, and the build says so. The Windows binary is pythonfmu's.

``build/fmus/manifest.json`` records a hash of the sources the FMUs were built from; the
orchestrator rebuilds when the sources no longer match (``ensure_built``).

A build replaces files only in a folder that is the build's own (:func:`refusal`): the project's
``build/fmus``, a new or empty folder, or a folder an earlier build made (its manifest, with the
folder's identity, and nothing but the FMUs, the manifest and the lock). Any other folder, a
user's folder of FMUs among them, is refused; the orchestrator uses such a folder as it is.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import fcntl
import hashlib
import importlib
import importlib.util
import json
import os
import py_compile
import re
import shutil
import sys
import zipfile
from pathlib import Path
from typing import Callable, Iterator

from orchestrator.core import native
from orchestrator.core.ownership import alive, identity

ROOT = Path(__file__).resolve().parent
DEFAULT_DEST = ROOT / "build" / "fmus"
MANIFEST = "manifest.json"
LOCK = ".lock"
TOOL = "servo-line build_fmus"
FORMAT = 2
STAGE_PREFIX = ".build-"
"""The build's working folder inside its destination, ``.build-PID``."""


NATIVE_SOURCE = native.SOURCES / "servo_fmi2.c"
PYTHON_CONFIG = "servo-line-python.txt"
COMPILED_CACHE = ROOT / "build" / "compiled"  # each build package's compiled models, for the next build of them
PACKAGE_PREFIX = "servo_line_"
"""The build's package is this and the first :data:`PACKAGE_DIGITS` hex digits of :func:`sources_hash`."""
PACKAGE_DIGITS = 12
PACKAGED = ("models", "fmus", "pythonfmu")
"""The top-level packages the FMU's code imports that become subpackages of the build's package."""
SLAVE_FILE = "servo-line-slave.txt"
"""``resources/servo-line-slave.txt``: the slave module the project's binary imports, by its full name."""
SLAVE_BASE = ("__init__.py", "_component.py", "_model_description.py")
"""The modules of ``fmus`` every FMU holds besides the slaves (``_documentation.py`` is the build's)."""
BYTECODE = "pycache"
"""Beside each of the package's modules, in this folder, its bytecode for this Python (hash-checked
against the source); the project's binary renames the folder ``__pycache__`` where it unzipped
the FMU, so that Python's import uses it there and no host compiles the package again."""


def source_files() -> list[Path]:
    """The files the FMUs are built from, in a fixed order."""
    files = [p for pattern in ("models/**/*.py", "models/**/*.pxd", "fmus/**/*.py") for p in sorted(ROOT.glob(pattern))]
    return files + [NATIVE_SOURCE, Path(native.__file__).resolve(), Path(__file__).resolve()]


def pythonfmu_folder() -> Path:
    """Where pythonfmu is installed, found without importing it (its ``__init__`` imports its builder)."""
    spec = importlib.util.find_spec("pythonfmu")
    if spec is None or spec.origin is None:
        raise ImportError("pythonfmu is not installed (pip install pythonfmu==0.7.0)")
    return Path(spec.origin).parent


def sources_hash() -> str:
    """SHA-256 over the source files' paths and contents and the pythonfmu version."""
    text = (pythonfmu_folder() / "_version.py").read_text()
    version = re.search(r"""__version__\s*=\s*['"]([^'"]+)['"]""", text)
    digest = hashlib.sha256(f"pythonfmu {version.group(1) if version else text}\n".encode())
    for path in source_files():
        digest.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def package_name(sources: str) -> str:
    """The Python package of the FMUs built from the sources of hash ``sources`` (:func:`sources_hash`)."""
    return PACKAGE_PREFIX + sources[:PACKAGE_DIGITS]


def renamed_imports(source: str, package: str, path: str = "<source>") -> str:
    """``source`` with its absolute imports of :data:`PACKAGED` made imports from ``package``,
    line for line (``from models.x import y`` -> ``from <package>.models.x import y``, ``import
    models`` -> ``import <package>.models as models``); relative imports are left as they are.

    Raises
    ------
    ValueError
        For an import this cannot rename in place (``import models.x`` without ``as``, one over
        several lines), naming ``path`` and the line.
    """
    data = source.encode()
    starts = [0]
    for line in data.splitlines(keepends=True):
        starts.append(starts[-1] + len(line))
    edits = []
    for node in ast.walk(ast.parse(data, path)):
        if not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        start = starts[node.lineno - 1] + node.col_offset
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.split(".")[0] in PACKAGED:
            found = re.compile(rb"from\s+(" + re.escape(node.module.encode()) + rb")\b").match(data, start)
            if found is None:
                raise ValueError(f"{path}:{node.lineno}: cannot rename the import of {node.module}")
            edits.append((found.start(1), found.end(1), f"{package}.{node.module}"))
        elif isinstance(node, ast.Import) and any(a.name.split(".")[0] in PACKAGED for a in node.names):
            if node.end_lineno != node.lineno or any("." in a.name and not a.asname for a in node.names):
                raise ValueError(f"{path}:{node.lineno}: write 'import a.b as b' on one line, for the FMU's package")
            names = [f"{package}.{a.name} as {a.asname or a.name}" if a.name.split(".")[0] in PACKAGED
                     else a.name + (f" as {a.asname}" if a.asname else "") for a in node.names]
            edits.append((start, starts[node.end_lineno - 1] + node.end_col_offset, "import " + ", ".join(names)))
    for begin, end, text in sorted(edits, reverse=True):
        data = data[:begin] + text.encode() + data[end:]
    return data.decode()


def stage_package(stage: Path, package: str) -> Path:
    """Write the build's package into ``stage/package``: ``models``, ``fmus`` (the slave base and
    every slave) and pythonfmu's modules as its subpackages, their imports renamed
    (:func:`renamed_imports`). Only sources: compiled files of the tree are not copied (a module's
    full name is part of its compiled form; the package's own are built inside it).

    Returns
    -------
    Path
        The package's folder.
    """
    from fmus import SLAVES

    root = stage / package
    sources = {Path("models") / p.relative_to(ROOT / "models") for p in (ROOT / "models").rglob("*.py")
               if "__pycache__" not in p.parts}
    sources |= {Path("fmus") / name for name in SLAVE_BASE} | {Path("fmus") / f"{m}.py" for m in SLAVES.values()}
    files = {root / s: ROOT / s for s in sources}
    files |= {root / "pythonfmu" / p.name: p for p in pythonfmu_folder().glob("*.py")}  # as pythonfmu's builder does
    files[root / "__init__.py"] = None
    for target, source in sorted(files.items()):
        target.parent.mkdir(parents=True, exist_ok=True)
        text = (f'"""servo-line\'s FMU code of one build ({", ".join(PACKAGED)}) under a name of its own: see '
                f'build_fmus.py."""\n') if source is None else source.read_text(encoding="utf-8")
        if target == root / "pythonfmu" / "__init__.py":  # the FMU never builds FMUs: no builder (nor its imports)
            text = text.replace("from .builder import FmuBuilder\n", "")
        target.write_text(renamed_imports(text, package, str(source)), encoding="utf-8")
        cached = Path(importlib.util.cache_from_source(str(target)))
        py_compile.compile(str(target), cfile=str(target.parent / BYTECODE / cached.name), doraise=True,
                           invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
    return root


def expected_fmus(dest: Path = DEFAULT_DEST) -> list[Path]:
    """The FMU files a complete build leaves in ``dest``."""
    from fmus import SLAVES

    return [dest / f"{name}.fmu" for name in SLAVES]


def compile_binary(folder: Path, say: Callable[[str], None] = print) -> Path | None:
    """The project's FMI binary compiled into ``folder`` (:mod:`orchestrator.core.native`), or
    ``None`` (said) without a C compiler."""
    compiler = native.c_compiler()
    if compiler is None:
        say("warning: no C compiler (cc, or $CC): the FMUs keep pythonfmu 0.7.0's binary, which loads only in a "
            "Python FMI host (FMPy, this orchestrator); other FMI tools need libpython preloaded and may crash at "
            "exit. Install gcc and rebuild (python build_fmus.py --force) for FMUs any FMI tool can load")
        return None
    return native.compile_library(NATIVE_SOURCE, folder / "servo_fmi2.so", compiler)


def python_config() -> str:
    """``resources/servo-line-python.txt``: the Python the FMU's binary loads in a host without one."""
    import sysconfig

    lines = ["# The Python this FMU was built with, for hosts that do not run Python themselves;",
             "# SERVO_LINE_PYTHON=/path/to/python3 chooses another (one with numpy, and scipy).",
             f"version={sysconfig.get_python_version()}"]
    library = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY") or ""
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and library:
        lines.append("library=" + os.path.join(sysconfig.get_config_var("LIBDIR") or "", library))
    lines.append(f"home={sys.base_prefix}")
    seen = []
    for module in ("numpy", "scipy"):
        try:
            folder = str(Path(importlib.import_module(module).__file__).parents[1])
        except ImportError:
            continue
        if folder not in seen:
            seen.append(folder)
            lines.append(f"path={folder}")
    return "\n".join(lines) + "\n"


def install_binary(fmu: Path, binary: Path, identifier: str, config: str, slave: str) -> None:
    """Put the project's binary in place of pythonfmu's Linux one, the Python it loads and the
    slave module it imports (``slave``, in the build's package) into the FMU's resources (whose
    Python file says, to the orchestrator too, that the binary is ours)."""
    rebuilt = fmu.with_suffix(".rebuilt")
    ours = f"binaries/linux64/{identifier}.so"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(rebuilt, "w", zipfile.ZIP_DEFLATED) as target:
        for item in source.infolist():
            if item.filename != ours:
                target.writestr(item, source.read(item))
        target.write(binary, ours)
        target.writestr(f"resources/{PYTHON_CONFIG}", config)
        target.writestr(f"resources/{SLAVE_FILE}", slave + "\n")
    rebuilt.replace(fmu)


def _manifest(dest: Path) -> dict | None:
    try:
        manifest = json.loads((Path(dest) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return manifest if isinstance(manifest, dict) else None


def up_to_date(dest: Path = DEFAULT_DEST) -> bool:
    """Whether ``dest`` holds every FMU, built from the current sources."""
    manifest = _manifest(dest)
    return (manifest is not None and manifest.get("sources") == sources_hash()
            and all(p.is_file() for p in expected_fmus(dest)))


def built_here(dest: Path) -> bool:
    """Whether ``dest`` is a folder a build made: its manifest is this tool's, names the folder
    by its identity, and nothing but the FMUs, the manifest, the lock and stages is there."""
    dest = Path(dest)
    manifest = _manifest(dest)
    try:
        if (manifest is None or manifest.get("tool") != TOOL or manifest.get("format") != FORMAT
                or manifest.get("folder") != identity(dest)):
            return False
        ours = {p.name for p in expected_fmus(dest)} | {MANIFEST, LOCK}
        return all(name in ours or name.startswith(STAGE_PREFIX) for name in os.listdir(dest))
    except OSError:
        return False


def refusal(dest: Path) -> str | None:
    """Why a build may not write into ``dest``, or ``None`` if it may: the project's own
    ``build/fmus``, a folder that does not exist yet, an empty folder, or :func:`built_here`."""
    dest = Path(dest)
    try:
        if dest.resolve() == DEFAULT_DEST.resolve() or not os.path.lexists(dest):
            return None
        if dest.is_symlink() or not dest.is_dir():
            return "exists and is not a folder"
        if not os.listdir(dest) or built_here(dest):
            return None
    except OSError as e:
        return f"cannot be read: {e.strerror or e}"
    return ("holds files a build of this tool did not make there (a folder of your own FMUs?); a build writes only "
            "into build/fmus, a new or empty folder, or a folder it built before: give another folder")


@contextlib.contextmanager
def _locked(dest: Path) -> Iterator[None]:
    """Serialise builds into ``dest`` across processes (parallel sweeps start at once)."""
    dest.mkdir(parents=True, exist_ok=True)
    with open(dest / LOCK, "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


@contextlib.contextmanager
def _stage(dest: Path) -> Iterator[Path]:
    """The build's working folder ``dest/.build-PID``, removed afterwards; the stages of builds
    whose process no longer runs (killed) are removed first (``dest`` is the build's own)."""
    for entry in dest.glob(f"{STAGE_PREFIX}*"):
        pid = entry.name[len(STAGE_PREFIX):]
        if pid.isdigit() and not alive(int(pid)) and entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
    stage = dest / f"{STAGE_PREFIX}{os.getpid()}"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir()
    try:
        yield stage
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def build_all(dest: Path = DEFAULT_DEST, say: Callable[[str], None] = print,
              native: bool = True) -> list[Path]:
    """Build every FMU into ``dest`` (replacing what is there) and write the manifest; with
    ``native`` false, with pythonfmu's own Linux binary (for comparisons)."""
    from pythonfmu.builder import FmuBuilder

    from fmus import SLAVES
    from fmus._documentation import index_html
    from models._compiled import compile_package

    dest = Path(dest)
    with _locked(dest), _stage(dest) as stage:
        # Hashed before anything is read: sources edited during the build leave the manifest stale.
        sources = sources_hash()
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.so", "*.c", "*.pxd", "_compiled.json")  # (install's)
        shutil.copytree(ROOT / "models", stage / "models", ignore=ignore)
        (stage / "fmus").mkdir()
        for name in ("__init__.py", "_component.py", "_model_description.py"):
            shutil.copy2(ROOT / "fmus" / name, stage / "fmus" / name)
        if str(ROOT) not in sys.path:
            sys.path.insert(0, str(ROOT))
        binary = compile_binary(stage, say) if native else None
        config = python_config() if binary is not None else ""
        package = package_name(sources)
        packed = [stage / "models", stage / "fmus"] + ([stage_package(stage, package)] if binary is not None else [])
        if binary is not None:  # the package's models compiled under its name (models/_compiled.py), or kept
            compile_package(str(packed[-1] / "models"), f"{package}.models", say, str(COMPILED_CACHE))
        built = []
        for name, module in SLAVES.items():
            documentation = stage / "documentation" / name
            documentation.mkdir(parents=True)
            slave_class = getattr(importlib.import_module(f"fmus.{module}"), name)
            (documentation / "index.html").write_text(index_html(slave_class), encoding="utf-8")
            fmu = FmuBuilder.build_FMU(ROOT / "fmus" / f"{module}.py", dest=stage / "out", project_files=packed,
                                       documentation_folder=documentation)
            if binary is not None:
                install_binary(Path(fmu), binary, name, config, f"{package}.fmus.{module}")
            target = dest / f"{name}.fmu"
            shutil.move(str(fmu), target)
            built.append(target)
            say(f"built {target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}")
        (dest / MANIFEST).write_text(json.dumps({"tool": TOOL, "format": FORMAT, "folder": identity(dest),
                                                 "sources": sources, "fmus": sorted(p.name for p in built)},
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
    why = refusal(args.dest)
    if why:
        print(f"error: --dest {args.dest}: {why}", file=sys.stderr)
        return 2
    if not args.force and up_to_date(args.dest):
        print(f"FMUs in {args.dest} are up to date")
        return 0
    build_all(args.dest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
