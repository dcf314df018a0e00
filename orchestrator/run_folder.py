"""The files of a results folder that belong to its run: the ones its summary.json lists under
"files" (the summary itself, the CSV, the figures, the plots made of it since).

A file is listed before it is written, so whatever a run (or a plot of it) leaves is known as its
own. A rerun into the folder first removes exactly those files of the run before, and the
temporaries a killed writer left of them, never anything else: a user's own files stay. Only plain
names in the folder count; a listed name with a folder part, or a directory, is left alone.
"""
from __future__ import annotations

import json
from pathlib import Path

from . import atomic
from .results import SUMMARY_NAME, write_summary


def own_files(summary: dict) -> list[str]:
    """The plain file names a summary lists as its run's own."""
    listed = summary.get("files", []) if isinstance(summary, dict) else []
    names = listed.values() if isinstance(listed, dict) else listed if isinstance(listed, list) else []
    return [n for n in names if isinstance(n, str) and n not in ("", ".", "..") and "\0" not in n
            and "\\" not in n and Path(n).name == n]


def _summary(folder: Path, on_warning) -> dict | None:
    path = Path(folder) / SUMMARY_NAME
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        if on_warning is not None:
            on_warning(f"{path} cannot be read ({e}): the files of the run before it are kept")
        return None


def remove_previous(folder: Path, on_warning=None) -> list[str]:
    """Remove the files the folder's summary lists as its run's own (and their leftover temporaries);
    the names removed."""
    folder = Path(folder)
    summary = _summary(folder, on_warning)
    removed = []
    for name in own_files(summary or {}):
        for path in (folder / name, *atomic.leftovers(folder, name)):
            if path.is_symlink() or path.is_file():
                path.unlink()
                removed.append(path.name)
    return removed


def claim(folder: Path, name: str) -> None:
    """List `name` among the files of the folder's run (if the folder holds a run's summary), before writing it."""
    summary = _summary(folder, None)
    if isinstance(summary, dict) and name not in own_files(summary):
        summary["files"] = own_files(summary) + [name]
        write_summary(folder, summary)
