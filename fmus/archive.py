"""Writing an FMU archive reproducibly: sorted entries, fixed timestamps and modes. Entries copied
from another archive or a file are streamed, CHUNK bytes at a time, so an entry of any size takes
bounded memory."""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import BinaryIO

CHUNK = 1 << 20  # bytes of an entry held at a time while it is copied
TIMESTAMP = (1980, 1, 1, 0, 0, 0)


def entry_info(filename: str) -> zipfile.ZipInfo:
    """A deflated entry with the fixed timestamp."""
    info = zipfile.ZipInfo(filename, date_time=TIMESTAMP)
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def stream_entry(z: zipfile.ZipFile, info: zipfile.ZipInfo, source: BinaryIO, size: int) -> None:
    """Write the entry `info` of `size` bytes read from `source` (the same bytes as z.writestr of them)."""
    info.file_size = size  # as writestr sets it: it decides whether the entry needs ZIP64 fields
    with z.open(info, "w") as dest:
        shutil.copyfileobj(source, dest, CHUNK)


def write_zip(path: Path, entries: dict[str, bytes], source: Path | None = None) -> Path:
    """Write `entries` (archive name -> bytes) and every other file entry of the archive `source`
    (streamed) to `path` atomically: equal content, equal bytes. `source` may be `path` itself."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        with contextlib.ExitStack() as stack:
            zin = stack.enter_context(zipfile.ZipFile(source)) if source is not None else None
            copied = {i.filename: i for i in zin.infolist() if not i.is_dir() and i.filename not in entries} \
                if zin is not None else {}
            with zipfile.ZipFile(tmp, "w") as z:
                for filename in sorted({*entries, *copied}):
                    info = entry_info(filename)
                    mode = 0o755 if filename.startswith("binaries/") else 0o644
                    info.external_attr = mode << 16
                    if filename in entries:
                        z.writestr(info, entries[filename])
                    else:
                        with zin.open(copied[filename]) as data:
                            stream_entry(z, info, data, copied[filename].file_size)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def read_zip(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}


def normalise_zip(path: Path) -> None:
    """Rewrite an archive with sorted entries and fixed metadata."""
    write_zip(path, {}, source=path)
