"""The project's FMI binaries, compiled from C with the system's C compiler (``$CC``, ``cc`` or ``gcc``).

Two sources in ``fmus/native/``: ``servo_fmi2.c``, every component FMU's binary (``build_fmus.py``
compiles it), and ``system_fmi2.c``, the system FMU's (``orchestrate export-fmu``,
:mod:`orchestrator.exports.system_fmu`). Both are C99 against the FMI 2.0 headers FMPy ships
(``fmpy/c-code``), export only the FMI functions (``-fvisibility=hidden``) and link nothing but
libc and libdl.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

SOURCES = Path(__file__).resolve().parents[2] / "fmus" / "native"
"""The folder of the C sources."""
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Wno-format-truncation")
LINK = ("-Wl,--no-as-needed", "-l:libdl.so.2")
"""libdl by its file (Debian has no libdl.so link): glibc before 2.34 has dlopen there."""


def c_compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on the PATH; ``None`` if there is none."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 headers (``fmi2Functions.h``), FMPy's."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compile_library(source: Path, binary: Path, compiler: str) -> Path:
    """``source`` compiled with ``compiler`` into the shared library ``binary``.

    Raises
    ------
    RuntimeError
        When it does not compile, with the compiler's messages.
    """
    done = subprocess.run([compiler, *CFLAGS, "-I", str(fmi_headers()), "-o", str(binary), str(source), *LINK],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{compiler} could not compile {source}:\n{done.stderr}")
    return binary
