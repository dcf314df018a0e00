"""The folder a command writes into (--out), and the files in it that are quadload's own.

A run's own files are the ones its summary.json lists under "files" (the summary itself, the CSV, the
figures, the plots made of it since); an export's and a study's are the ones listed in the folder's
.quadload.files.json. A file is listed before it is written, so whatever a command leaves is known as
its own. A rerun into the folder first removes exactly those files of the run before, and the
temporaries a killed writer left of them, never anything else: a user's own files stay, and a command
refuses to overwrite one of them (NotOurs) unless given force. Only plain names in the folder count;
a listed name with a folder part, or a directory, is left alone.
"""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

from components.errors import QuadloadError

from . import atomic
from .results import SUMMARY_NAME, write_summary

LEDGER_NAME = ".quadload.files.json"  # the files an export or a study wrote into its folder


class OutFolderError(QuadloadError, OSError):
    """A folder a command cannot write into: names it and what is wrong."""


class NotOurs(QuadloadError, FileExistsError):
    """Files a command would overwrite that quadload did not write: names the folder and the files."""


def out_folder(folder: Path) -> Path:
    """The folder a command writes into, made if missing; OutFolderError naming it and what is wrong."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutFolderError(f"--out {folder}: {_cannot_make(folder, e)}") from None
    if not os.access(folder, os.W_OK):
        raise OutFolderError(f"--out {folder}: read-only folder (this user may not write in it)")
    return folder


def _cannot_make(folder: Path, e: OSError) -> str:
    if folder.exists() or folder.is_symlink():
        return "not a folder (a file is there)"
    above = next((p for p in folder.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        return f"cannot be made: {above} is a file, not a folder"
    if e.errno in (errno.EACCES, errno.EPERM):
        return f"cannot be made: this user may not write in {above}"
    if e.errno == errno.EROFS:
        return f"cannot be made: {above} is on a read-only file system"
    return f"cannot be made: {e.strerror}"


def own_files(summary: dict) -> list[str]:
    """The plain file names a summary (or a ledger) lists as its command's own."""
    listed = summary.get("files", []) if isinstance(summary, dict) else []
    names = listed.values() if isinstance(listed, dict) else listed if isinstance(listed, list) else []
    return [n for n in names if isinstance(n, str) and n not in ("", ".", "..") and "\0" not in n
            and "\\" not in n and Path(n).name == n]


def _read_json(path: Path, on_warning, what: str) -> dict | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        if on_warning is not None:
            on_warning(f"{path} cannot be read ({e}): {what}")
        return None


def _summary(folder: Path, on_warning) -> dict | None:
    return _read_json(Path(folder) / SUMMARY_NAME, on_warning, "the files of the run before it are kept")


def run_files(folder: Path) -> list[str]:
    """The files of the folder's run: those its summary lists, and the summary itself if it is one."""
    summary = _summary(folder, None)
    if not isinstance(summary, dict) or "files" not in summary:
        return []
    return [SUMMARY_NAME, *own_files(summary)]


def refuse_foreign(folder: Path, names, own, force: bool = False, on_notice=None) -> None:
    """NotOurs naming those of `names` present in `folder` that are not among `own`; with `force`,
    on_notice hears that they will be overwritten."""
    found = [n for n in names if n not in own and ((Path(folder) / n).exists() or (Path(folder) / n).is_symlink())]
    one = len(found) == 1
    if found and not force:
        raise NotOurs(f"--out {folder}: {', '.join(found)} {'was' if one else 'were'} not written by quadload: "
                      f"not overwriting {'it' if one else 'them'} (--force replaces {'it' if one else 'them'})")
    if found and on_notice is not None:
        on_notice(f"{folder}: overwriting {', '.join(found)}, which quadload did not write (--force)")


def claim_files(folder: Path, names, force: bool = False, on_notice=None) -> None:
    """Before an export or a study writes `names` into `folder`: refuse_foreign, then list them in its ledger."""
    folder = Path(folder)
    own = own_files(_read_json(folder / LEDGER_NAME, None, "") or {})
    refuse_foreign(folder, names, own, force, on_notice)
    listed = sorted({*own, *names})
    if listed != sorted(own):
        atomic.write_text(folder / LEDGER_NAME, json.dumps({"files": listed}, indent=1) + "\n")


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
