"""FMUs whose chosen FMI call misbehaves (tests/hosts/hostile_binary.c): a real FMU of the suite's
build with its binary wrapped, so that the call raises a signal inside the FMU, or sleeps until a
signal comes, and then logs, before the real call goes on."""
from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

from support.native_hosts import FMI_HEADERS, HOSTS, cc

BINARIES = "binaries/linux64"


def compile_shim(folder: Path, real_binary: Path) -> Path:
    """hostile_binary.c linked against a copy of `real_binary` (as real.so) in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(real_binary, folder / "real.so")
    return cc([HOSTS / "hostile_binary.c"], folder / "shim.so", "-shared", "-fPIC", f"-I{FMI_HEADERS}",
              f"-L{folder}", "-Wl,--no-as-needed", "-l:real.so", "-Wl,-rpath,$ORIGIN", "-ldl")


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
    entries[f"{BINARIES}/real.so"] = entries[binary]
    entries[binary] = (shim_folder / "shim.so").read_bytes()
    entries[f"{BINARIES}/hostile.txt"] = f"{function} {nth} {act} {marker}\n".encode()
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return out
