"""C sources compiled with the system gcc into cached shared libraries, loaded by ctypes.

One home for the project's run-time C builds: the recovery engine's generated solver
(:mod:`swarmdes.recovery.cengine`) and the simulator's compiled loops
(``swarmdes.sim``: ``avoidance_kernel``, ``native_rigid``, ``backends.point_mass_native``,
``controllers.mpc_native``). A library is keyed by the SHA-256 of its sources and
flags and kept in a private cache directory (mode 0700, owned by the user) under the
system temp dir, so a second process loads it with one ``dlopen`` (about a millisecond),
where a JIT compiler pays its own start-up in every process.

Floating point: the flags keep IEEE semantics (``-std=c99`` without fast-math, and
``-ffp-contract=off`` so that no multiply-add is fused), so a compiled loop computes
what the NumPy expression it replaces computes, operation for operation.

``SWARMDES_NATIVE=0`` in the environment turns the optional compiled paths off
(:func:`load_optional` returns None); the recovery engine, which has no other path,
still builds.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import stat
import subprocess
import tempfile
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import SwarmdesError
from .fileio import atomic_write_text

__all__ = [
    "CompilerMissing",
    "NativeBuildError",
    "DEFAULT_FLAGS",
    "cache_dir",
    "find_compiler",
    "build_shared_library",
    "native_enabled",
    "load_optional",
    "array_address",
]

#: Optimised, IEEE-exact (no fast-math, no fused multiply-add).
DEFAULT_FLAGS: tuple[str, ...] = ("-O2", "-ffp-contract=off")


class CompilerMissing(SwarmdesError, RuntimeError):
    """No C compiler (``gcc``) on the PATH."""


class NativeBuildError(SwarmdesError, RuntimeError):
    """gcc rejected a source (the first 2,000 characters of its message)."""


_CACHE: Path | None = None
_LOCK = threading.Lock()
_LOADED: dict[str, ctypes.CDLL | None] = {}


def cache_dir() -> Path:
    """The private cache of compiled libraries: a 0700 directory owned by the user.

    A directory of that name owned by someone else or open to others is not used;
    a fresh private one (``mkdtemp``) is made instead.
    """
    global _CACHE
    if _CACHE is not None:
        return _CACHE
    uid = os.getuid() if hasattr(os, "getuid") else 0
    path = Path(tempfile.gettempdir()) / f"swarmdes-csolver-{uid}"
    try:
        path.mkdir(mode=0o700, exist_ok=True)
        info = os.lstat(path)
        ok = (
            stat.S_ISDIR(info.st_mode)
            and info.st_uid == uid
            and stat.S_IMODE(info.st_mode) & 0o077 == 0
        )
    except OSError:
        ok = False
    if not ok:
        path = Path(tempfile.mkdtemp(prefix="swarmdes-csolver-"))
    _CACHE = path
    return path


def find_compiler(purpose: str = "the C engine") -> str:
    """The path of ``gcc``; :class:`CompilerMissing` naming ``purpose`` without it."""
    gcc = shutil.which("gcc")
    if gcc is None:
        raise CompilerMissing(f"{purpose} needs gcc on the PATH (apt-get install gcc)")
    return gcc


def build_shared_library(
    prefix: str,
    files: Mapping[str, str],
    main: str,
    flags: Sequence[str] = DEFAULT_FLAGS,
    *,
    purpose: str = "the C engine",
) -> Path:
    """Compile ``files`` (name -> text; ``main`` the one passed to gcc) into a shared
    library named after ``prefix`` and the content hash; return its path (cached)."""
    gcc = find_compiler(purpose)
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    digest.update("\0".join(flags).encode())
    base = cache_dir()
    lib = base / f"{prefix}-{digest.hexdigest()[:24]}.so"
    if lib.exists():
        return lib
    with _LOCK:
        work = Path(tempfile.mkdtemp(prefix="build-", dir=base))
        try:
            for name, text in files.items():
                atomic_write_text(work / name, text)
            out = work / "lib.so"
            cmd = [gcc, "-std=c99", *flags, "-fPIC", "-shared", "-o", str(out), str(work / main)]
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                raise NativeBuildError(f"gcc failed: {proc.stderr.strip()[:2000]}")
            # atomic: a concurrent process sees the old name or the whole library
            os.replace(out, lib)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    return lib


def native_enabled() -> bool:
    """False when ``SWARMDES_NATIVE=0`` is set or no gcc is on the PATH."""
    return os.environ.get("SWARMDES_NATIVE", "1") != "0" and shutil.which("gcc") is not None


def load_optional(prefix: str, source: str) -> ctypes.CDLL | None:
    """The library built from the one C file ``source``, or None where the compiled path
    is off (:func:`native_enabled`) or the build fails (the caller falls back to NumPy).

    Built and loaded once per process and source; ``SWARMDES_NATIVE=0`` set later in
    the process still turns it off.
    """
    if os.environ.get("SWARMDES_NATIVE", "1") == "0":
        return None
    key = prefix + "\0" + source
    if key in _LOADED:
        return _LOADED[key]
    lib: ctypes.CDLL | None = None
    if shutil.which("gcc") is not None:
        try:
            lib = ctypes.CDLL(str(build_shared_library(prefix, {"m.c": source}, "m.c")))
        except (OSError, SwarmdesError):
            lib = None
    _LOADED[key] = lib
    return lib


def array_address(a: Any, name: str = "array", dtype: str | None = None) -> int:
    """The data address of the C-contiguous NumPy array ``a`` (of ``dtype``, e.g.
    ``"float64"``, when given), for a compiled kernel to read or write in place; the
    caller keeps ``a`` alive while the kernel holds the address. A copy would lose what
    the kernel writes, so anything else is a TypeError naming ``name``."""
    flags = getattr(a, "flags", None)
    if flags is None or not flags.c_contiguous or (dtype is not None and a.dtype.name != dtype):
        kind = f"C-contiguous {dtype} array" if dtype else "C-contiguous array"
        raise TypeError(f"{name} must be a {kind} for a compiled kernel")
    return int(a.ctypes.data)
