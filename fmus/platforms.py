"""The platforms a native FMU carries binaries for, one vocabulary: the folder under `binaries/`.

FMI 2.0 names win64, linux64 and darwin64 (x86-64); FMI 2.0.5 says to use FMI 3.0's platform
tuples for anything else, so Linux on aarch64 is `aarch64-linux`. Every platform's binary is built
from the same sources with the same IEEE-exact flags (fmus/native_build.py CFLAGS); a platform other
than the build machine's is cross-compiled with the toolchain named here, whose Debian package the
error names when it is missing. docs/export.md says which folder each importing host looks in.
"""
from __future__ import annotations

import platform as _machine
import shutil
import sys
from dataclasses import dataclass

from .toolchain import NativeUnavailable, compiler


@dataclass(frozen=True)
class Platform:
    name: str                   # the folder under binaries/
    cross: str                  # the cross compiler's command ("": the build machine's own, toolchain.compiler)
    package: str                # what installs the cross compiler
    suffix: str                 # of the shared library
    flags: tuple[str, ...]      # beyond CFLAGS: what makes the binary small and its bytes the same on every build
    drop: tuple[str, ...] = ()  # CFLAGS that the toolchain refuses or ignores with a warning


PLATFORMS = {p.name: p for p in (
    Platform("linux64", "x86_64-linux-gnu-gcc", "gcc-x86-64-linux-gnu", ".so", ()),
    # mingw-w64: the DLL imports KERNEL32 and msvcrt only (every Windows has them), about 125 kB stripped;
    # no link timestamp, so the same sources give the same bytes
    Platform("win64", "x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64", ".dll",
             ("-s", "-static-libgcc", "-Wl,--no-insert-timestamp"), ("-fPIC",)),
    Platform("aarch64-linux", "aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu", ".so", ("-s",)),
)}


def host() -> str:
    """The platform of this machine."""
    machine = _machine.machine().lower()
    if sys.platform.startswith("linux") and machine in ("x86_64", "amd64"):
        return "linux64"
    if sys.platform.startswith("linux") and machine in ("aarch64", "arm64"):
        return "aarch64-linux"
    if sys.platform == "darwin":
        return "darwin64"
    if sys.platform == "win32" and sys.maxsize > 2**32:
        return "win64"
    raise NativeUnavailable(f"no FMU platform name for {sys.platform} on {machine}")


def command(name: str) -> list[str]:
    """The compiler that builds platform `name`'s binary on this machine."""
    if name == host():
        return [compiler()]
    p = PLATFORMS.get(name)
    if p is None:
        raise NativeUnavailable(f"no platform named {name!r}; known: {', '.join(PLATFORMS)}")
    if shutil.which(p.cross) is None:
        raise NativeUnavailable(f"{name}: its compiler {p.cross} is not installed; install the Debian package "
                                f"{p.package} (scripts/setup.sh does, as root)")
    return [p.cross]


def flags(name: str, cflags: tuple[str, ...]) -> list[str]:
    """cflags as platform `name`'s toolchain takes them, and its own after them."""
    p = PLATFORMS.get(name)
    if p is None or name == host():
        return list(cflags)
    return [f for f in cflags if f not in p.drop] + list(p.flags)


def suffix(name: str) -> str:
    return PLATFORMS[name].suffix if name in PLATFORMS else {"darwin64": ".dylib"}.get(name, ".so")


def parse(text: str) -> tuple[str, ...]:
    """`--platforms`: "all", "installed" (the host and every platform whose toolchain is here) or a
    comma-separated list; the host first, then PLATFORMS' order. NativeUnavailable naming what is unknown."""
    if text == "all":
        names = set(PLATFORMS)
    elif text == "installed":
        names = {n for n in PLATFORMS if n == host() or shutil.which(PLATFORMS[n].cross)}
    else:
        names = {n.strip() for n in text.split(",") if n.strip()}
        unknown = sorted(n for n in names if n not in PLATFORMS and n != host())
        if unknown or not names:
            raise NativeUnavailable(f"--platforms: {', '.join(unknown) or 'nothing'} is not a platform; known: "
                                    f"{', '.join(PLATFORMS)} (or all, installed)")
    return tuple(n for n in dict.fromkeys([host(), *PLATFORMS]) if n in names)
