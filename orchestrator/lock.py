"""One writer per results folder: a lock file that names the process holding the folder.

DIR/.quadload.lock holds JSON naming the pid, the host, the wall-clock start and what holds it
("run", "plot", ...). It is written in full under a temporary name and then hard-linked to its
name, which fails if the name exists: creation is exclusive and a reader never sees half of it.

A lock whose process is gone (same host, and no process with that pid, or one started at another
moment than the one recorded: the pid was reused) is stale and is taken over, with a notice. Two
processes that find the same stale lock take turns under flock() on it, and only the one that
still finds the stale file in place replaces it. A lock from another host cannot be checked from
here and counts as held.
"""
from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import json
import os
import socket
from dataclasses import dataclass
from pathlib import Path

from components.errors import QuadloadError

LOCK_NAME = ".quadload.lock"


class FolderLocked(QuadloadError, RuntimeError):
    """A folder another live process holds: names the folder and the holder."""


@dataclass(frozen=True)
class Holder:
    pid: int
    host: str
    started: str
    what: str
    pid_start: int | None = None  # the process's start in clock ticks since boot (Linux), to tell a reused pid

    def describe(self) -> str:
        if self.pid < 0:
            return "an unknown process (the lock file cannot be read; remove it if no quadload uses the folder)"
        return f"quadload {self.what}, pid {self.pid} on host {self.host}, since {self.started}"


def _pid_start(pid: int) -> int | None:
    """Field 22 of /proc/PID/stat (after the command name, which may hold spaces and parentheses)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return int(f.read().rsplit(b")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return None


def _me(what: str) -> Holder:
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return Holder(os.getpid(), socket.gethostname(), now, what, _pid_start(os.getpid()))


def _alive(holder: Holder) -> bool:
    if holder.host != socket.gethostname():
        return True  # cannot be checked from here
    try:
        os.kill(holder.pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, another user's
    now = _pid_start(holder.pid)
    return holder.pid_start is None or now is None or now == holder.pid_start


def _read(path: Path) -> Holder | None:
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
        return Holder(int(d["pid"]), str(d["host"]), str(d["started"]), str(d.get("what", "run")),
                      d.get("pid_start"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError):
        return Holder(-1, "", "", "")  # counts as held: never taken over


def holder(folder: Path) -> Holder | None:
    """The live process holding `folder` (this one included), or None when it is free or its lock is stale."""
    found = _read(Path(folder) / LOCK_NAME)
    return found if found is not None and _alive(found) else None


def _take_over(path: Path, tmp: Path) -> Holder | None:
    """Replace the lock at `path` by `tmp` if its holder is gone: the replaced holder, or None if it
    was not stale (or vanished meanwhile: the caller tries again)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        old = _read(path) if same else None
        if old is None or _alive(old):
            return None
        os.replace(tmp, path)
        return old
    finally:
        os.close(fd)


def _acquire(folder: Path, what: str, on_notice) -> Holder:
    path, me = folder / LOCK_NAME, _me(what)
    tmp = folder / f"{LOCK_NAME}.{me.pid}.tmp"
    try:
        tmp.write_text(json.dumps(me.__dict__) + "\n", encoding="utf-8")
        for _ in range(100):  # a holder that ends or a stale lock replaced meanwhile: look again
            try:
                os.link(tmp, path)
                return me
            except FileExistsError:
                pass
            old = _take_over(path, tmp)
            if old is not None:
                if on_notice is not None:
                    on_notice(f"{folder}: took over the lock left by {old.describe()}, which is no longer running")
                return me
            found = holder(folder)
            if found is not None:
                raise FolderLocked(f"{folder} is in use by {found.describe()} (lock file {path}); "
                                   "nothing was written")
        raise FolderLocked(f"{folder}: could not take the lock {path}: it kept changing hands")
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _release(folder: Path, me: Holder) -> None:
    path = folder / LOCK_NAME
    found = _read(path)
    if found is not None and (found.pid, found.started, found.pid_start) == (me.pid, me.started, me.pid_start):
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


@contextlib.contextmanager
def folder_lock(folder: Path, what: str = "run", on_notice=None, create: bool = True, read_only: bool = False):
    """Hold `folder` for the block (created if missing and `create`); FolderLocked, before any file
    is touched, if another live process holds it. on_notice(text) hears of a stale lock taken over.
    read_only: the caller writes nothing there, so a folder it may not write (no lock file possible)
    is read as it is, unless a live process holds it; the block then gets None."""
    folder = Path(folder)
    if create:
        folder.mkdir(parents=True, exist_ok=True)
    elif not folder.is_dir():
        raise FileNotFoundError(f"no such folder: {folder}")
    try:
        me = _acquire(folder, what, on_notice)
    except OSError as e:
        if e.errno not in (errno.EROFS, errno.EACCES, errno.EPERM):
            raise
        found = holder(folder)
        if found is not None:
            raise FolderLocked(f"{folder} is in use by {found.describe()}; nothing was written") from None
        if not read_only:
            raise FolderLocked(f"{folder}: cannot write the lock file {folder / LOCK_NAME}: {e.strerror}") from None
        yield None
        return
    try:
        yield me
    finally:
        _release(folder, me)
