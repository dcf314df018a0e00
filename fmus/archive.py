"""Writing an FMU archive reproducibly: sorted entries, fixed timestamps and modes."""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path


def write_zip(path: Path, entries: dict[str, bytes]) -> Path:
    """Write `entries` (archive name -> bytes) to `path` atomically: equal content, equal bytes."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w") as z:
            for filename in sorted(entries):
                info = zipfile.ZipInfo(filename, date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                mode = 0o755 if filename.startswith("binaries/") else 0o644
                info.external_attr = mode << 16
                z.writestr(info, entries[filename])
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
    write_zip(path, read_zip(path))
