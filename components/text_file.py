"""Reading a file a block is given, as untrusted input; what the C models' text_file.c does, in its words.

Only a regular file is opened: a FIFO, a device or a folder is refused from its metadata, so that
nothing blocks on it; and it is read only up to a size cap, so that nothing endless fills the
memory. The reasons given quote nothing of the file's content.
"""
from __future__ import annotations

import errno
import os
import stat


class FileRefused(Exception):
    """The file cannot be read; `reason` says why without quoting it, `absent` when no file has the name."""

    def __init__(self, reason: str, absent: bool = False):
        self.reason, self.absent = reason, absent
        super().__init__(reason)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "neither a file nor a folder"


def _check(st: os.stat_result, cap: int, cap_name: str) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise FileRefused(f"not a regular file: {_kind(st.st_mode)}")
    if st.st_size > cap:
        raise FileRefused(f"{st.st_size} bytes, more than {cap_name} = {cap}")


def _system(e: OSError) -> FileRefused:
    return FileRefused(os.strerror(e.errno) if e.errno else str(e), absent=e.errno == errno.ENOENT)


def read_file(path: str, cap: int, cap_name: str) -> bytes:
    """The bytes of the regular file `path`, at most `cap` of them (the limit `cap_name` sets); else
    FileRefused, whose reason is "not a regular file: a FIFO", "70000000 bytes, more than <cap_name> =
    67108864" or the system's text for an error opening or reading it."""
    try:
        _check(os.stat(path), cap, cap_name)
        # opened without blocking, then looked at again: the name may have been given to another file
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except OSError as e:
        raise _system(e) from None
    try:
        _check(os.fstat(fd), cap, cap_name)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(cap + 1)    # one byte more than allowed shows a file that grew after its stat
    except OSError as e:
        raise _system(e) from None
    finally:
        os.close(fd)
    if len(data) > cap:
        raise FileRefused(f"grew past {cap_name} = {cap} bytes while it was read")
    return data
