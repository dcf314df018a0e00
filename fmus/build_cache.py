"""One build at a time per cache entry: what makes a cache shared by concurrent runs cheap and safe.

An entry is written to a temporary name and renamed (fmus/archive.py write_zip), so a reader never
sees half a file even without this module. What the lock adds: when several runs start at once on
an empty cache (a sweep's workers, two terminals), one compiles and the others wait for its file
instead of each compiling the same sources. The lock is an advisory flock on `<entry>.lock` beside
the entry, released when its holder exits however it exits; where flock does not exist (Windows)
the builds simply run side by side and the last rename wins, with the same bytes.
"""
from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Callable

try:
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms the project builds on
    fcntl = None


@contextlib.contextmanager
def exclusive(path: Path):
    """Held while `path` is being made; a second holder waits."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a+b") as lock:
        if fcntl is not None:
            fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(lock, fcntl.LOCK_UN)


def cached(path: Path, make: Callable[[Path], object]) -> Path:
    """`path`, made by make(path) (which must write it atomically) unless it exists already."""
    if path.is_file():
        return path
    with exclusive(path):
        if not path.is_file():  # another process may have made it while this one waited
            make(path)
    return path
