"""FMUs whose chosen FMI call misbehaves (tests/hosts/hostile_binary.c): a real FMU of the suite's
build with its binary wrapped, so that the call raises a signal inside the FMU, or sleeps until a
signal comes, and then logs, before the real call goes on."""
from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

from support.native_hosts import FMI_HEADERS, HOSTS, cc

BINARIES = "binaries/linux64"


def real_name(shim_folder: Path) -> str:
    """The name the real binary has beside its shim: one per shim, as a process that loads two shims
    would bind the second to the first's real binary if both had the same name."""
    return f"real_{shim_folder.name}.so"


def compile_shim(folder: Path, real_binary: Path) -> Path:
    """hostile_binary.c linked against a copy of `real_binary` (as real_name(folder)) in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(real_binary, folder / real_name(folder))
    return cc([HOSTS / "hostile_binary.c"], folder / "shim.so", "-shared", "-fPIC", f"-I{FMI_HEADERS}",
              f"-L{folder}", "-Wl,--no-as-needed", f"-l:{real_name(folder)}", "-Wl,-rpath,$ORIGIN", "-ldl")


def hostile(fmu: Path, out: Path, shim_folder: Path, function: str, act: str, marker: Path, nth: int = 1) -> Path:
    """A copy of `fmu` at `out` whose `function` (e.g. "ExitInitializationMode") misbehaves with
    `act` ("raise:15", "wait") at its nth call, writing `marker` when it begins."""
    with zipfile.ZipFile(fmu) as z:
        entries = {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}
    [binary] = [name for name in entries if name.startswith(f"{BINARIES}/") and name.endswith(".so")]
    if not (shim_folder / "shim.so").is_file():
        real = shim_folder / "original.so"
        real.parent.mkdir(parents=True, exist_ok=True)
        real.write_bytes(entries[binary])
        compile_shim(shim_folder, real)
    entries[f"{BINARIES}/{real_name(shim_folder)}"] = entries[binary]
    entries[binary] = (shim_folder / "shim.so").read_bytes()
    entries[f"{BINARIES}/hostile.txt"] = f"{function} {nth} {act} {marker} {real_name(shim_folder)}\n".encode()
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return out
