"""Compiles the models' hot modules with Cython (``models/_compiled.py`` lists them).

``pip install -e .`` runs this; the modules stay plain Python (Cython's pure-Python mode) and
run as they are where no compiler or no Cython is found, which the install then says.
"""

import hashlib
import json
import os
import runpy
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
COMPILED = runpy.run_path(str(HERE / "models" / "_compiled.py"))
LOOP = ("stepping", "fmi_stepping")
"""The master's compiled loop (orchestrator/core/stepping.py), beside the models."""
OPENMP = ["-fopenmp"]
"""The loop steps a large system's instances on several threads (OpenMP); a compiler without it
builds the loop without, serial."""
DIRECTIVES = COMPILED["DIRECTIVES"]
FLAGS = COMPILED["C_FLAGS"]


def extensions():
    """The Cython extensions, or none (with a message) without Cython."""
    try:
        from Cython.Build import cythonize
    except ImportError:
        print("servo-line: Cython not found: the models run on the pure path (slower)", file=sys.stderr)
        return []
    modules = [Extension(f"models.{name}", [f"models/{name.replace('.', '/')}.py"], extra_compile_args=FLAGS)
               for name in COMPILED["MODULES"]]
    modules += [Extension(f"orchestrator.core.{name}", [f"orchestrator/core/{name}.py"],
                          extra_compile_args=FLAGS + OPENMP, extra_link_args=OPENMP) for name in LOOP]
    try:
        return cythonize(modules, compiler_directives=DIRECTIVES, quiet=True, nthreads=os.cpu_count() or 1)
    except Exception as e:  # Cython's errors are printed above it
        print(f"servo-line: Cython could not translate the models ({e}): they run on the pure path (slower)",
              file=sys.stderr)
        return []


class OptionalBuildExt(build_ext):
    """Builds the extensions if it can, on every core; without a compiler the models run on the pure path."""

    def finalize_options(self):
        super().finalize_options()
        if not self.parallel:
            self.parallel = os.cpu_count() or 1

    def build_extension(self, ext):
        try:
            super().build_extension(ext)
        except Exception:
            if ext.extra_link_args != OPENMP:
                raise
            print(f"servo-line: {ext.name} without OpenMP: it steps every instance on one thread", file=sys.stderr)
            ext.extra_compile_args, ext.extra_link_args = FLAGS, []
            super().build_extension(ext)

    def run(self):
        try:
            super().run()
        except Exception as e:  # no compiler: the pure path, said once
            print(f"servo-line: the models could not be compiled ({e}); they run on the pure path (slower)",
                  file=sys.stderr)
            return
        for package, names in (("models", COMPILED["MODULES"]), ("orchestrator/core", LOOP)):
            manifest = {name: hashlib.sha256((HERE / package / f"{name.replace('.', '/')}.py").read_bytes()).hexdigest()
                        for name in names}
            for folder in {HERE / package, Path(self.build_lib) / package}:
                if folder.is_dir():
                    (folder / COMPILED["MANIFEST"]).write_text(json.dumps(manifest, indent=1) + "\n")


setup(ext_modules=extensions(), cmdclass={"build_ext": OptionalBuildExt})
