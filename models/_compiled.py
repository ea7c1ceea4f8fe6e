"""Which modules of ``models`` run compiled, and whether each compiled one is current.

The models are written once, in Cython's pure-Python mode: each module in :data:`MODULES` is
plain Python that runs as it is, and ``pip install`` (``setup.py``) also compiles it with Cython
into an extension module beside it, which Python then imports instead. The hot path (a model's
``_kernel``, the strategies it calls) is typed so that the compiled step runs without Python.

A compiled module is used only while it is current: ``setup.py`` writes :data:`MANIFEST` with
the SHA-256 of each source it compiled, and :func:`use_current` (run when this module is
imported, which ``models/__init__`` does before anything else) loads the ``.py`` instead of a compiled module whose source
has changed since, saying so once, so that an edit takes effect before the next install.
``SERVO_LINE_PURE=1`` in the environment runs every module on the pure path (the tests check
both).

Without a compiler (or without Cython at install time) everything runs on the pure path: the
same results, about 50 times slower per step (:func:`status` says which path is taken).
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import sys
import warnings

MODULES = ("interface", "numerics", "waves", "oil", "cavitation", "cylinder.friction", "cylinder.piston", "cylinder.model",
           "line.friction", "line.unsteady", "line.cavitation", "line.moc", "valve.ports", "valve.edges", "valve.metering",
           "valve.spool", "valve.servovalve", "signal", "volume", "sources", "controller")
"""The modules compiled, in the order they are compiled (``setup.py`` reads this tuple), by their names in
``models`` (``line.moc`` is ``models/line/moc.py``)."""
MANIFEST = "_compiled.json"
"""The file beside this one that lists the compiled modules' source hashes."""
DIRECTIVES = {"language_level": 3, "boundscheck": False, "wraparound": False, "cdivision": True, "cpow": True,
              "initializedcheck": False}
"""Cython's directives for the compiled modules (setup.py and the FMUs' build use these)."""
C_FLAGS = ["-O2", "-g0"]
"""The C compiler's flags for the compiled modules (after Python's own, so these win): -O2 as the
measuring stick is built, no debugging information. Against Python's default -O3 -g they halve the
compilation (the generated C is large), and the arithmetic is the same: IEEE at every -O level
without -ffast-math, and the baseline x86-64 has no fused multiply-add to contract into."""
PURE_ENVIRONMENT = "SERVO_LINE_PURE"
"""Set to ``1``: every module runs on the pure path."""

_here = os.path.dirname(os.path.abspath(__file__))
_status: dict[str, str] = {}


def source_hash(path: str) -> str:
    """The SHA-256 of a source file, as the manifest lists it."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def source_file(folder: str, name: str) -> str:
    """The source of the module ``name`` of :data:`MODULES` in the package folder ``folder``."""
    return os.path.join(folder, *name.split(".")) + ".py"


def _compiled_file(name: str) -> str | None:
    return _compiled_file_in(_here, name)


class _Sources(importlib.abc.MetaPathFinder):
    """Finds the modules of :data:`MODULES` of a package as their sources, ahead of their compiled
    forms: each is loaded when first imported, after its own package (``models.line`` for
    ``models.line.moc``), as any module is."""

    def __init__(self, package: str):
        self.sources = {f"{package}.{name}": source_file(_here, name) for name in MODULES}

    def find_spec(self, fullname, path=None, target=None):
        source = self.sources.get(fullname)
        return None if source is None else importlib.util.spec_from_file_location(fullname, source)


def use_current(package: str) -> None:
    """Have the pure sources loaded instead of the compiled modules of ``package`` if one is not current.

    Compiled modules share their C types (a compiled line is a compiled model), so they are
    taken all together or not at all: one changed source, or ``SERVO_LINE_PURE``, and every
    module of :data:`MODULES` runs from its source.

    Parameters
    ----------
    package : str
        The package's name as imported (``models``; another name inside an FMU).
    """
    try:
        with open(os.path.join(_here, MANIFEST)) as f:
            manifest = json.load(f)
    except (OSError, ValueError):
        manifest = {}
    missing = [name for name in MODULES if _compiled_file(name) is None]
    if len(missing) == len(MODULES):
        _status.update({name: "pure (not compiled)" for name in MODULES})
        return
    stale = [name for name in MODULES if name not in missing
             and manifest.get(name) != source_hash(source_file(_here, name))]
    pure = os.environ.get(PURE_ENVIRONMENT, "") not in ("", "0")
    if not (missing or stale or pure):
        _status.update({name: "compiled" for name in MODULES})
        return
    why = (PURE_ENVIRONMENT if pure else f"{', '.join(stale)} changed since compiled" if stale
           else f"{', '.join(missing)} not compiled")
    _status.update({name: f"pure ({why})" for name in MODULES})
    if not pure:
        warnings.warn(f"models: {why}: running the sources (slower); `pip install -e .` compiles them again",
                      stacklevel=3)
    sys.meta_path.insert(0, _Sources(package))


def status() -> dict[str, str]:
    """How each module of :data:`MODULES` runs: ``compiled`` or ``pure (why)``."""
    return dict(_status)


def compile_package(folder: str, package: str, say=print, cache: str | None = None) -> bool:
    """Compile the modules of :data:`MODULES` of a copy of this package under another name.

    For the FMUs (``build_fmus.py``): ``folder`` is the copy, imported as ``package`` (its imports
    of ``models`` renamed already); the augmenting ``.pxd`` files are written beside it with their
    cimports renamed the same way, the modules compiled in place (by Cython, then the C
    compiler, without debugging information), the manifest written, and the C and ``.pxd`` files
    removed (an FMU needs neither).
    ``cache``: a folder that keeps the compiled modules of each package name (the name is the
    sources' hash), so that another build of the same sources copies them instead.

    Returns
    -------
    bool
        Whether they were compiled; ``False`` (said) where Cython or a compiler is missing, and
        the copy runs on the pure path.
    """
    import re

    written = []
    for pxd in sorted(_files(_here, ".pxd")):
        with open(os.path.join(_here, pxd)) as f:
            text = re.sub(r"^(from\s+)models\.", rf"\1{package}.", f.read(), flags=re.M)
        written.append(os.path.join(folder, pxd))
        with open(written[-1], "w") as f:
            f.write(text)
    try:
        return _compiled_or_kept(folder, package, say, cache)
    finally:
        for path in written:
            os.remove(path)


def _compiled_or_kept(folder: str, package: str, say, cache: str | None) -> bool:
    """:func:`compile_package`'s compilation, or the cached modules of the same package copied."""
    import shutil

    kept = os.path.join(cache, package) if cache else None
    if kept and _complete(kept):
        for name in _files(kept, ""):
            shutil.copy2(os.path.join(kept, name), os.path.join(folder, name))
        return True
    if not _compile_in(folder, package, say):
        return False
    with open(os.path.join(folder, MANIFEST), "w") as f:
        json.dump({name: source_hash(source_file(folder, name)) for name in MODULES}, f, indent=1)
    if kept:  # written whole under a temporary name, then renamed: a cache entry is complete or absent
        os.makedirs(cache, exist_ok=True)
        partial = f"{kept}.partial-{os.getpid()}"
        for name in [MANIFEST] + [os.path.relpath(_compiled_file_in(folder, m), folder) for m in MODULES]:
            os.makedirs(os.path.dirname(os.path.join(partial, name)), exist_ok=True)
            shutil.copy2(os.path.join(folder, name), os.path.join(partial, name))
        try:
            os.rename(partial, kept)
        except OSError:  # another build kept it first
            shutil.rmtree(partial, ignore_errors=True)
    return True


def _files(folder: str, suffix: str) -> list[str]:
    """The files under ``folder`` whose names end in ``suffix``, as paths relative to it."""
    return [os.path.relpath(os.path.join(where, name), folder) for where, _, names in os.walk(folder)
            for name in names if name.endswith(suffix)]


def _complete(kept: str) -> bool:
    """Whether a cache entry holds every compiled module and the manifest."""
    return os.path.isfile(os.path.join(kept, MANIFEST)) and all(_compiled_file_in(kept, m) for m in MODULES)


def _compile_in(folder: str, package: str, say) -> bool:
    """Cython and the C compiler over the copy's modules, in a process of their own."""
    import subprocess
    import tempfile

    root = os.path.dirname(os.path.dirname(folder)) if package.count(".") else os.path.dirname(folder)
    paths = [os.path.join(*package.split("."), *name.split(".")) + ".py" for name in MODULES]
    script = ("import os, sys\nfrom setuptools import Extension, setup\nfrom Cython.Build import cythonize\n"
              f"directives = {DIRECTIVES!r}\n"
              f"modules = [Extension(p[:-3].replace('/', '.'), [p], extra_compile_args={C_FLAGS!r}, "
              f"extra_link_args=['-s']) for p in {paths!r}]\n"
              "cores = str(os.cpu_count() or 1)\n"
              "setup(ext_modules=cythonize(modules, compiler_directives=directives, quiet=True, nthreads=int(cores)), "
              "script_args=['build_ext', '--inplace', '-j', cores, '-t', sys.argv[1]])\n")
    with tempfile.TemporaryDirectory(prefix="servo-line-compile-") as temporary:
        done = subprocess.run([sys.executable, "-c", script, temporary], cwd=root, capture_output=True, text=True)
    for name in MODULES:
        c_file = source_file(folder, name)[:-3] + ".c"
        if os.path.exists(c_file):
            os.remove(c_file)
    if done.returncode != 0 or not all(_compiled_file_in(folder, name) for name in MODULES):
        say(f"the FMUs' models could not be compiled; they run on the pure path (slower): "
            f"{(done.stderr or done.stdout).strip().splitlines()[-1:] or ['no output']}")
        return False
    return True


def _compiled_file_in(folder: str, name: str) -> str | None:
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = os.path.join(folder, *name.split(".")) + suffix
        if os.path.isfile(path):
            return path
    return None


if __package__:  # imported as part of the package (setup.py reads this file on its own)
    use_current(__package__)
