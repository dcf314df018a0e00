"""Compiled kernels: C sources in this folder, built with the system C compiler and called through ctypes.

Why: the laws are a few hundred flops on 3-vectors per step, and numpy's per-call overhead (1-5 us
for a 3-vector) is what the steps cost (issue 7's profile). The numpy implementations stay as the
reference (`kernel = "numpy"`); tests hold the two to each other.

Where a library comes from, first found:
  1. `<name>_<tag>.so` beside this file: the FMU build puts one there, so an FMU needs no compiler
     (loaded when this module is imported: see _load_prebuilt);
  2. the cache folder `$QUADLOAD_NATIVE_CACHE`, else `$XDG_CACHE_HOME/quadload/native`, else
     `~/.cache/quadload/native`: compiled there on first use.
The tag hashes the source, the headers beside it (vec3.h: shared 3-vector helpers), the compiler flags and the platform, so a changed source never loads a
stale library. Compilation writes a temporary file and renames it, so parallel workers are safe.
Flags: -O2 without -ffast-math, so the kernels keep IEEE semantics and give the same bytes
on every run.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import types
from pathlib import Path

import numpy as np

from ..errors import QuadloadError
from ..interface import check_kernel, kernel_variable  # noqa: F401 - for the plant

HERE = Path(__file__).resolve().parent
CFLAGS = ("-O2", "-std=c99", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off")
LIBS = ("-lm",)


class NativeUnavailable(QuadloadError):
    """A compiled kernel is asked for and can be neither found nor built."""


def sources(src: Path = HERE) -> list[Path]:
    return sorted(src.glob("*.c"))


def tag(name: str, src: Path = HERE) -> str:
    h = hashlib.sha256((src / f"{name}.c").read_bytes())
    for header in sorted(src.glob("*.h")):   # every kernel may include any of them
        h.update(header.name.encode() + b"\0" + header.read_bytes())
    h.update(repr((CFLAGS, LIBS, sys.platform, platform.machine())).encode())
    return h.hexdigest()[:12]


def library_file(name: str, src: Path = HERE) -> str:
    return f"{name}_{tag(name, src)}.so"


def cache_dir() -> Path:
    if os.environ.get("QUADLOAD_NATIVE_CACHE"):
        return Path(os.environ["QUADLOAD_NATIVE_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "quadload" / "native"


def compiler() -> str:
    cc = os.environ.get("CC")
    if cc and not shutil.which(cc):
        raise NativeUnavailable(f"the C compiler in CC, {cc!r}, is not found; unset CC to use cc, gcc or clang")
    cc = cc or next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)
    if not cc:
        raise NativeUnavailable("no C compiler found (cc, gcc, clang; or set CC) to build the native kernels; "
                                "install one, or set the parameter kernel = \"numpy\"")
    return cc


def build(name: str, dest_dir: Path, src: Path = HERE) -> Path:
    """Compile src/<name>.c into dest_dir/<name>_<tag>.so (atomically) and return its path."""
    dest_dir.mkdir(parents=True, exist_ok=True)
    dest = dest_dir / library_file(name, src)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}_", suffix=".so", dir=dest_dir)
    os.close(fd)
    try:
        # compile from this folder by bare name: the object then holds no absolute path
        r = subprocess.run([compiler(), *CFLAGS, "-o", tmp, f"{name}.c", *LIBS], cwd=src,
                           capture_output=True, text=True)
        if r.returncode:
            raise NativeUnavailable(f"compiling components/native/{name}.c failed:\n{r.stderr.strip()}")
        os.replace(tmp, dest)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return dest


def _load_prebuilt() -> dict[str, ctypes.CDLL]:
    """Every library prebuilt beside its source (inside an FMU), loaded now, at import.

    fmus/build.py has an FMU import its whole bundle at once because hosts such as fmpy delete the
    extraction folder after a run while a second FMU of the same bundle in that process goes on
    using the imported modules; a library looked up later (its tag reads the source) would be gone."""
    found = {}
    for src in sources():
        path = HERE / library_file(src.stem)
        if path.exists():
            found[src.stem] = ctypes.CDLL(str(path))
    return found


_PREBUILT = types.MappingProxyType(_load_prebuilt())   # read-only after import


@functools.lru_cache(maxsize=None)
def library(name: str) -> ctypes.CDLL:
    """The loaded library of components/native/<name>.c (built on first use if need be)."""
    if name in _PREBUILT:
        return _PREBUILT[name]
    prebuilt = HERE / library_file(name)
    path = prebuilt if prebuilt.exists() else cache_dir() / library_file(name)
    if not path.exists():
        path = build(name, cache_dir())
    return ctypes.CDLL(str(path))


def function(name: str, symbol: str, nargs: int):
    """The C function `int symbol(double *, ..., double *)` of library `name`, arguments as float64 arrays."""
    f = getattr(library(name), symbol)
    f.argtypes = [ctypes.c_void_p] * nargs
    f.restype = ctypes.c_int
    return f


def pointer(a: np.ndarray) -> int:
    """The data address of a C-contiguous float64 array, for `function`'s arguments."""
    if a.dtype != np.float64 or not a.flags.c_contiguous:
        raise TypeError("native kernels take C-contiguous float64 arrays")
    return a.ctypes.data
