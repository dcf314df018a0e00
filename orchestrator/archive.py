"""FMU archives are untrusted input: check every entry before extracting anything.

An entry is refused if it would be written outside the extraction folder ("zip slip": `..`
components, an absolute path, a drive letter, a backslash that Windows would read as a
separator) or if it is a symbolic link; an archive is refused if it would expand to more than
MAX_TOTAL_BYTES. `safe_extract` extracts only an archive `check_archive` accepts, and checks once
more, on the resolved paths, that every file lands inside the folder.
"""
from __future__ import annotations

import re
import stat
import zipfile
from pathlib import Path, PurePosixPath

from components.errors import QuadloadError

MAX_TOTAL_BYTES = 2**31  # 2 GiB: FMUs of this project are a few MB
_DRIVE = re.compile(r"^[A-Za-z]:")


class ArchiveError(QuadloadError, ValueError):
    """An archive that is not extracted: names the file and the offending entry."""


def _entry_problem(name: str) -> str | None:
    if not name:
        return "has an empty name"
    if "\x00" in name:
        return "contains a NUL character"
    if "\\" in name:
        return "contains a backslash (FMI archives use '/' only)"
    if name.startswith("/") or _DRIVE.match(name):
        return "is an absolute path"
    if ".." in PurePosixPath(name).parts:
        return "contains '..' and would be written outside the extraction folder"
    return None


def check_archive(path: Path | str) -> list[zipfile.ZipInfo]:
    """The entries of a zip archive, all safe to extract; ArchiveError naming the first bad one."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            entries = zf.infolist()
    except (OSError, zipfile.BadZipFile, zipfile.LargeZipFile) as e:
        raise ArchiveError(f"{path}: not a readable zip archive ({e})") from None
    total = 0
    for info in entries:
        problem = _entry_problem(info.filename)
        if problem is None and stat.S_ISLNK(info.external_attr >> 16):
            problem = "is a symbolic link"
        if problem:
            raise ArchiveError(f"{path}: entry {info.filename!r} {problem}; the archive is refused, nothing "
                               "was extracted")
        total += info.file_size
    if total > MAX_TOTAL_BYTES:
        raise ArchiveError(f"{path}: expands to {total} bytes, more than the {MAX_TOTAL_BYTES} allowed; refused")
    return entries


def safe_extract(path: Path | str, folder: Path | str) -> Path:
    """Extract a checked archive into `folder` (created); the folder, or ArchiveError before any file is written."""
    entries = check_archive(path)
    folder = Path(folder)
    root = folder.resolve()
    for info in entries:
        target = (root / info.filename).resolve()
        if target != root and root not in target.parents:
            raise ArchiveError(f"{path}: entry {info.filename!r} would be written to {target}, outside {root}; "
                               "the archive is refused, nothing was extracted")
    folder.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path) as zf:
        zf.extractall(root, members=entries)
    return folder
