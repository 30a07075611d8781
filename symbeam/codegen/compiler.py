"""The C compiler: found on the ``PATH``, run on the generated translation units side by side.

The generated sources (:mod:`symbeam.codegen.generate`) come in two translation units, each compiled by
its own compiler process at the same time: ``_dae.c`` (the equations, evaluated at every step
and Newton iteration) with ``-O1``, ``_jac.c`` (their Jacobian, evaluated when the integrator
refreshes its Newton matrix, and the readout, once a run) with ``-O1`` too up to
:data:`OPTIMISE_MAX_LINES` lines, ``-O0`` beyond (the compile time of ``-O1`` grows faster
than the code: AMM 7's 207,000-line Jacobian unit takes 20 s with it, 7 s without).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import warnings
from pathlib import Path

from ..errors import bad_value

#: Optimisation flags of the translation units: the equations; their Jacobian and the readout.
FLAGS = {"dae": "-O1", "jac": "-O1"}
#: The flags of other units (the integrator of :mod:`symbeam.simulation.radau`).
OTHER_FLAGS = "-O2"
#: Longest Jacobian unit compiled with ``-O1`` (the Jacobian at ``-O0`` is two to three times slower).
OPTIMISE_MAX_LINES = 60_000


def flags(src: Path) -> str:
    """The optimisation flag of a generated translation unit."""
    part = src.stem.rsplit("_", 1)[-1]
    if part == "jac" and src.read_text().count("\n") > OPTIMISE_MAX_LINES:
        return "-O0"
    return FLAGS.get(part, OTHER_FLAGS)


def c_name(out: str | Path, flag: str = "out") -> str:
    """The C name of the sources written to the folder ``out``: its last part with ``-`` as ``_``,
    which must then be a C identifier (it prefixes every generated function).

    >>> c_name("build/wu-haug")
    'wu_haug'
    >>> c_name("build/1st.try")
    Traceback (most recent call last):
    ...
    ValueError: out='build/1st.try' is not allowed: a folder whose last part is a C name (letters, digits, _ or -, starting with a letter, no two _ or - in a row): it names the generated functions
    """
    name = Path(out).name.replace("-", "_")
    # CasADi's own rule for the names of the functions it writes: a letter first, no "__"
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name) or "__" in name:
        raise bad_value(flag, str(out), "a folder whose last part is a C name (letters, digits, _ or -, starting "
                                        "with a letter, no two _ or - in a row): it names the generated functions")
    return name


def find_compiler() -> str | None:
    """The C compiler: ``$CC`` if set, else the first of ``cc``, ``gcc``, ``clang`` on the PATH.
    A ``$CC`` that is not found is reported (once a process, as a warning) with the fallback taken."""
    wanted = os.environ.get("CC", "").strip()
    if wanted:
        path = shutil.which(wanted.split()[0])
        if path:
            return path
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            break
    else:
        path = None
    if wanted and wanted not in _REPORTED:
        _REPORTED.add(wanted)
        warnings.warn(f"symbeam: the compiler $CC={wanted!r} is not found; "
                      + (f"using {path} instead" if path else "no other C compiler (cc, gcc, clang) either"),
                      stacklevel=2)
    return path


#: The ``$CC`` values already reported as missing.
_REPORTED: set[str] = set()


def compile_library(sources: list[Path], target: Path, compiler: str) -> Path:
    """Compile the ``_dae.c`` and ``_jac.c`` sources (side by side, one compiler process each)
    into the shared library ``target``."""
    jobs = []
    for src in sources:
        if src.suffix != ".c":
            continue
        cmd = [compiler, flags(src), "-fPIC", "-c", str(src), "-o", str(src.with_suffix(".o"))]
        # a process group of its own: an interrupt or a failure stops the compiler's own children
        # (cc1, as) too, not only the driver
        jobs.append((cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                           start_new_session=True)))
    try:
        for cmd, job in jobs:
            out, err = job.communicate()
            if job.returncode:
                raise subprocess.CalledProcessError(job.returncode, cmd, out, err)
    finally:
        for _, job in jobs:                      # an interrupt or a failure leaves no compiler running
            if job.poll() is None:
                os.killpg(job.pid, signal.SIGKILL)
                job.wait()
    objs = [cmd[-1] for cmd, _ in jobs]
    tmp = target.with_suffix(f".{os.getpid()}.tmp")
    subprocess.run([compiler, "-shared", *objs, "-o", str(tmp), "-lm"], check=True, capture_output=True, text=True)
    os.replace(tmp, target)                      # atomic: concurrent runs never see half a file
    return target
