"""Files that appear whole or not at all: written under a temporary name beside the target, flushed
to disk, then renamed over it (a rename within a folder is atomic). A reader, or a power cut, sees
the old file or the new one, never half of one. The temporary name is `.NAME.PID.tmp`; one left by
a process that died is recognised by `leftovers`."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path


def temporary_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def leftovers(folder: Path, name: str) -> list[Path]:
    """Temporary files of `name` in `folder` left by processes that ended while writing it."""
    return sorted(p for p in Path(folder).glob(f".{name}.*.tmp") if p.name[len(name) + 2:-4].isdigit())


@contextlib.contextmanager
def replacing(path: Path):
    """Yield the temporary path to write; on success it replaces `path`, on any failure it is removed."""
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def write_bytes(path: Path, data: bytes) -> Path:
    with replacing(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def figure_path(path: Path) -> Path:
    """Where a figure saved as `path` lands: a name without a suffix gets .png, as matplotlib gives it."""
    path = Path(path)
    return path if path.suffix else path.with_suffix(".png")


def save_figure(fig, path: Path, **options) -> Path:
    """fig.savefig into `path`, atomically, in the format its suffix names."""
    path = figure_path(path)
    with replacing(path) as tmp:
        fig.savefig(tmp, format=path.suffix[1:], **options)
    return path
