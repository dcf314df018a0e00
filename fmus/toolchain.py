"""What building C needs from the machine: a compiler, and where built files are cached.

The cache root is `$QUADLOAD_NATIVE_CACHE/..`, else `$XDG_CACHE_HOME/quadload`, else
`~/.cache/quadload`: FMUs go to its `fmus/` (fmus/native_build.py), other libraries (the master's
C loop) to its `libraries/`.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from components.errors import QuadloadError


class NativeUnavailable(QuadloadError):
    """C is to be built and cannot be: no compiler, a failed compile, no FMI headers."""


def cache_dir() -> Path:
    """`$QUADLOAD_NATIVE_CACHE`, else `<XDG cache>/quadload/native`: its parent is the cache root."""
    if os.environ.get("QUADLOAD_NATIVE_CACHE"):
        return Path(os.environ["QUADLOAD_NATIVE_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "quadload" / "native"


def compiler() -> str:
    """$CC if set (it must exist), else the first of cc, gcc, clang on PATH."""
    cc = os.environ.get("CC")
    if cc and not shutil.which(cc):
        raise NativeUnavailable(f"the C compiler in CC, {cc!r}, is not found; unset CC to use cc, gcc or clang")
    cc = cc or next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)
    if not cc:
        raise NativeUnavailable("no C compiler found (cc, gcc, clang; or set CC) to build the native models; "
                                "install one (scripts/setup.sh does, as root)")
    return cc
