"""Results of one run, in one folder: results.csv (written as it goes) and summary.json.

CSV: time first, then one column per recorded variable named instance.variable; a comma inside
an index is written ';' (plant.load.R[1;2]), because fmpy.util.read_csv splits the header at
every comma. Values are written exactly and identically on every machine: repr() of the double
(shortest round-trip), integers as integers, booleans as 1/0. Same run, same bytes.
"""
from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import subprocess
import time as clock
from pathlib import Path

from .observers import Observer

CSV_NAME, SUMMARY_NAME = "results.csv", "summary.json"
FORMAT = {"Real": float.__repr__, "Integer": str, "Boolean": lambda b: "1" if b else "0"}


def csv_column(name: str) -> str:
    return name.replace(",", ";")


class CsvRecorder(Observer):
    """Appends one row per sample; flushes at least every `flush_seconds` of wall time and on finish."""

    def __init__(self, path: Path, flush_seconds: float = 0.5):
        self.path, self.flush_seconds = Path(path), flush_seconds
        self.rows, self._file = 0, None

    def start(self, columns, types, start_time, stop_time):
        formats = [FORMAT[t] for t in types]
        # all Real (the usual case): one map() pass, no Python call per value
        if len(set(formats)) == 1:
            self._cells = lambda row, f=formats[0]: map(f, row)
        else:
            self._cells = lambda row: map(_apply, formats, row)
        self._file = open(self.path, "w", encoding="utf-8", newline="\n")
        self._file.write(",".join(["time"] + [csv_column(c) for c in columns]) + "\n")
        self._file.flush()
        self._flushed = clock.monotonic()

    def sample(self, time, row):
        self._file.write(",".join([repr(time), *self._cells(row)]) + "\n")
        self.rows += 1
        if clock.monotonic() - self._flushed > self.flush_seconds:
            self._file.flush()
            self._flushed = clock.monotonic()

    def finish(self, status):
        if self._file is not None:
            self._file.close()
            self._file = None


def _apply(f, x):
    return f(x)


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def _git(root: Path) -> dict:
    def git(*args):
        r = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10)
        return r.stdout.strip() if r.returncode == 0 else None
    try:
        commit = git("rev-parse", "HEAD")
        # --no-optional-locks: a plain status refreshes the index under .git/index.lock, so runs of a
        # sweep (in parallel) would make the user's own git commands fail with "index.lock exists"
        dirty = git("--no-optional-locks", "status", "--porcelain")
        return {"commit": commit, "dirty": bool(dirty) if commit else None}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def environment() -> dict:
    """Versions and source revision, so a result can be traced to what produced it."""
    root = Path(__file__).resolve().parents[1]
    return {"python": platform.python_version(), "platform": platform.platform(),
            **{p: _version(p) for p in ("numpy", "fmpy", "pythonfmu")}, "git": _git(root)}


def write_summary(folder: Path, summary: dict) -> Path:
    """Replace summary.json in one step, so a reader never sees half a file."""
    path = Path(folder) / SUMMARY_NAME
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path
