"""Results of one run, in one folder: results.csv (written as it goes) and summary.json.

CSV: time first, then one column per recorded variable named instance.variable; a comma inside
an index is written ';' (plant.load.R[1;2]), because fmpy.util.read_csv splits the header at
every comma. Values are written exactly and identically on every machine: repr() of the double
(shortest round-trip), integers as integers, booleans as 1/0. Same run, same bytes.
"""
from __future__ import annotations

import contextlib
import importlib.metadata
import json
import os
import platform
import subprocess
import time as clock
from pathlib import Path

import numpy as np

from components.errors import QuadloadError

from . import atomic
from .lock import holder
from .observers import Observer

CSV_NAME, SUMMARY_NAME = "results.csv", "summary.json"
INCOMPLETE = "incomplete"  # how a reader sees a 'running' summary whose process is gone
FORMAT = {"Real": float.__repr__, "Integer": str, "Boolean": lambda b: "1" if b else "0"}


def csv_column(name: str) -> str:
    return name.replace(",", ";")


class RecordingError(QuadloadError, RuntimeError):
    """The results could not be written (disk full, a file-size limit, ...): names file, bytes kept and the OS error."""


class CsvRecorder(Observer):
    """Appends whole rows only: rows gather in memory and go out in one write at least every
    `flush_seconds` of wall time, whenever `most_bytes` of them wait, and at the end, so the file grows
    row by row. The byte bound keeps the buffer (and the memory one write takes) small whatever the
    machine's speed. If a write fails, the file is cut back to its last whole row and RecordingError
    says so."""

    def __init__(self, path: Path, flush_seconds: float = 0.5, most_bytes: int = 64 * 1024):
        self.path, self.flush_seconds, self.most_bytes = Path(path), flush_seconds, most_bytes
        self.rows, self.bytes, self._fd, self._pending, self._waiting = 0, 0, None, [], 0

    def start(self, columns, types, start_time, stop_time):
        formats = [FORMAT[t] for t in types]
        # all Real (the usual case): one map() pass, no Python call per value
        if len(set(formats)) == 1:
            self._cells = lambda row, f=formats[0]: map(f, row)
        else:
            self._cells = lambda row: map(_apply, formats, row)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self._write((",".join(["time"] + [csv_column(c) for c in columns]) + "\n").encode("utf-8"), 0)
        self._flushed = clock.monotonic()

    def sample(self, time, row):
        line = ",".join([repr(time), *self._cells(row)]) + "\n"
        self._pending.append(line)
        self._waiting += len(line)
        if self._waiting >= self.most_bytes or clock.monotonic() - self._flushed > self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        """Write the rows gathered so far (RecordingError if the system refuses them)."""
        if self._fd is None or not self._pending:
            return
        data, rows = "".join(self._pending).encode("utf-8"), len(self._pending)
        self._pending, self._waiting = [], 0
        self._write(data, rows)
        self._flushed = clock.monotonic()

    def _write(self, data: bytes, rows: int) -> None:
        view, done = memoryview(data), 0
        try:
            while done < len(data):
                done += os.write(self._fd, view[done:])
        except OSError as e:
            whole = data.rfind(b"\n", 0, done) + 1  # what was written, up to its last whole row
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, self.bytes + whole)
            self.bytes += whole
            self.rows += data.count(b"\n", 0, whole) if rows else 0
            self._close()
            kept = f"kept {self.bytes} bytes: the header and {self.rows} whole rows" if self.bytes else "nothing was kept"
            raise RecordingError(f"cannot write {self.path}: {e} ({kept})") from None
        self.bytes += len(data)
        self.rows += rows

    def _close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def finish(self, status):
        try:
            self.flush()
        finally:
            self._close()


def _apply(f, x):
    return f(x)


def package_version(package: str) -> str | None:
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
            **{p: package_version(p) for p in ("numpy", "fmpy", "pythonfmu")}, "git": _git(root)}


def _summary_text(summary: dict) -> str:
    return json.dumps(summary, indent=2, allow_nan=True) + "\n"


def write_summary(folder: Path, summary: dict) -> Path:
    """Replace summary.json in one step, so a reader never sees half a file."""
    return atomic.write_text(Path(folder) / SUMMARY_NAME, _summary_text(summary))


IN_BRIEF = ("scenario", "status", "error", "error_headline", "files", "metrics")  # what a summary keeps at least


def overwrite_summary(folder: Path, summary: dict) -> None:
    """Write summary.json over the one there, within the space it takes: the last resort when it cannot
    be replaced (a full disk has no room for the second copy a replacement needs). Not atomic, so only
    then; if the whole summary does not fit, the IN_BRIEF part of it. OSError if even that fails."""
    with open(Path(folder) / SUMMARY_NAME, "r+b") as f:
        room = os.fstat(f.fileno()).st_size
        data = _summary_text(summary).encode("utf-8")
        if len(data) > room:
            data = _summary_text({k: summary[k] for k in IN_BRIEF if k in summary}).encode("utf-8")
        f.write(data)
        f.truncate()
        f.flush()
        os.fsync(f.fileno())


def load_summary(folder: Path, on_warning=None) -> dict | None:
    """summary.json of a results folder (None if it has none or it cannot be read, which on_warning
    hears). A summary still 'running' whose process is gone (no other live process holds the folder:
    killed, or the machine lost power) reads as status 'incomplete', and on_warning says so."""
    path = Path(folder) / SUMMARY_NAME
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        _say(on_warning, f"{path} cannot be read ({e}): the run it describes is unknown")
        return None
    if not isinstance(summary, dict):
        _say(on_warning, f"{path} is not a run summary: the run it describes is unknown")
        return None
    if summary.get("status") == "running":
        found = holder(folder)
        if found is None or found.pid == os.getpid():
            _say(on_warning, f"{folder}: the run did not finish (summary.json still says 'running' and no process "
                 "is writing the folder: it was killed or the machine stopped): its results are incomplete")
            summary["status"] = INCOMPLETE
    return summary


def _say(on_warning, text: str) -> None:
    if on_warning is not None:
        on_warning(text)


def read_results(path: Path, on_warning=None) -> tuple[list[str], np.ndarray]:
    """(column names, data) of a results CSV or of a results folder. A last row without its line end
    (the writer was killed while writing it) is left out, and on_warning says so."""
    path = Path(path)
    if path.is_dir():
        path = path / CSV_NAME
    text = path.read_bytes().decode("utf-8")
    whole = text.rfind("\n") + 1
    if whole == 0:
        raise ValueError(f"{path}: no complete header line: the run recorded nothing")
    if whole < len(text):
        _say(on_warning, f"{path}: the last row is incomplete ({len(text) - whole} bytes after the last whole row, "
             "its writer stopped while writing it): left out")
    lines = text[:whole].splitlines()
    header = lines[0].split(",")
    if len(lines) == 1:
        return header, np.empty((0, len(header)))
    return header, np.loadtxt(lines[1:], delimiter=",", ndmin=2)
