"""The cache of compiled libraries: where it is, and every library in it checked before it is loaded.

A library is kept with its SHA-256 digest beside it (``<name>.sha256``), both moved into place
by a rename (a concurrent run sees the whole file or none). Before a library is loaded,
:func:`verified` checks that it is a whole shared object (its ELF header and section table lie
inside the file: a truncated one would crash the process that maps it) and that it matches its
digest; one that does not is rebuilt in place with one warning (:func:`rebuilt`). A cache that
cannot be written is replaced, for the process, by a temporary folder, with one warning
(:func:`cache_dir`).
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import itertools
import os
import shutil
import struct
import sys
import tempfile
import warnings
from pathlib import Path


def cache_dir() -> Path:
    """Where compiled libraries are kept: ``$SYMBEAM_CACHE`` or ``~/.cache/symbeam``; a temporary
    folder (one warning a process) when that cannot be made or written."""
    wanted = Path(os.environ.get("SYMBEAM_CACHE") or Path.home() / ".cache" / "symbeam")
    return _writable(wanted)


@functools.lru_cache(maxsize=None)
def _writable(wanted: Path) -> Path:
    try:
        wanted.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=wanted, prefix=".probe-"):
            pass
        return wanted
    except OSError as err:
        fallback = Path(tempfile.mkdtemp(prefix="symbeam-cache-"))
        warnings.warn(f"symbeam: the cache {wanted} cannot be written ({err.strerror or err}); compiled libraries "
                      f"go to {fallback} for this run (set SYMBEAM_CACHE to a writable folder)", RuntimeWarning,
                      stacklevel=4)
        return fallback


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def whole_shared_object(path: Path) -> bool:
    """Whether ``path`` is an ELF shared object whose section header table lies inside the file
    (a truncated library fails this: its table is written last). Where shared objects are not
    ELF (macOS, Windows) any file that is not empty passes: the digest alone checks it."""
    with open(path, "rb") as f:
        head = f.read(64)
        size = os.fstat(f.fileno()).st_size
    if not sys.platform.startswith(("linux", "freebsd")):
        return size > 0
    if len(head) < 64 or head[:4] != b"\x7fELF" or head[4] not in (1, 2) or head[5] not in (1, 2):
        return False
    wide, order = head[4] == 2, "<" if head[5] == 1 else ">"
    shoff, = struct.unpack_from(order + ("Q" if wide else "I"), head, 0x28 if wide else 0x20)
    shentsize, shnum = struct.unpack_from(order + "HH", head, 0x3A if wide else 0x2E)
    return shoff > 0 and shoff + shentsize * shnum <= size


NO_DIGEST = "no digest beside it"


def verified(lib: Path) -> str | None:
    """``None`` when ``lib`` can be loaded: it exists, is a whole shared object and matches the
    digest written beside it when it was built; else what is wrong with it."""
    try:
        if not lib.exists():
            return "missing"
        if not whole_shared_object(lib):
            return "truncated or not a shared library"
        stamp = lib.with_suffix(".sha256")
        if not stamp.exists():
            return NO_DIGEST
        return None if stamp.read_text(errors="replace").strip() == digest(lib) else "its digest does not match"
    except OSError as err:
        return f"unreadable ({err.strerror or err})"


def publish(lib: Path) -> None:
    """Write the digest of the freshly built ``lib`` beside it (a temporary name, then a rename)."""
    stamp = lib.with_suffix(f".{os.getpid()}.sha256")
    stamp.write_text(digest(lib))
    os.replace(stamp, lib.with_suffix(".sha256"))


def rebuilt(lib: Path, why: str) -> None:
    """Say, once, that the cached ``lib`` is rebuilt and why (not for a library never built, nor
    for one without its digest: a library of a version that wrote none, or one whose writer
    stopped between the library and its digest; neither is known to be damaged)."""
    if why not in ("missing", NO_DIGEST):
        warnings.warn(f"symbeam: the cached library {lib} is unusable ({why}); rebuilding it", RuntimeWarning,
                      stacklevel=4)


_ALIASES = itertools.count()


def fresh_name(lib: Path) -> Path:
    """A name of its own for ``lib``, rebuilt after this process loaded another file under its
    name (the dynamic loader would hand back the library it has by that name): a hard link (a
    copy where links fail), removed when the process ends."""
    alias = lib.with_name(f"{lib.stem}.{os.getpid()}-{next(_ALIASES)}{lib.suffix}")
    try:
        os.link(lib, alias)
    except OSError:
        shutil.copy2(lib, alias)
    atexit.register(alias.unlink, missing_ok=True)
    return alias


def load_or_build(lib: Path, build, load, errors: tuple):
    """``(load(path), path, cached)`` of the cached ``lib``: loaded as it is when it passes its
    checks (:func:`verified`), else built first (``build()`` writes ``lib``; its digest is then
    published) with one warning for a damaged file (:func:`rebuilt`); a load failing with one of
    ``errors`` (another library under the name, with its digest) is rebuilt once and loaded by a
    name of its own (:func:`fresh_name`). The build's own errors, and a second load's, propagate."""
    why = verified(lib)
    for attempt in range(2):
        if why is not None:
            rebuilt(lib, why)
            build()
            publish(lib)
        path = fresh_name(lib) if attempt else lib       # the file loaded under lib's name is another
        try:
            return load(path), path, why is None
        except errors as err:
            if attempt:
                raise
            why = f"another library's, or not loadable: {str(err).strip()[-120:]}"
