"""The native flavour of an FMU: the component's C model behind the shared FMI 2.0 layer, no Python.

An FMU holds
    modelDescription.xml          from the component's Interface (fmus/description.py), listing
                                  sources/ in <SourceFiles>
    binaries/<platform>/<id>.so   compiled here, IEEE-exact (no fast-math, no contraction), libc and libm only
    sources/                      every .c and .h the binary was built from, flat, with the generated
                                  model_layout.h: an importer on another platform compiles the .c files
                                  against its FMI 2.0 headers and gets the same model
The GUID is derived from the sources (the layout header included), so equal sources give equal
bytes, and a binary knows the GUID of its own description (model_layout.h defines it).
Builds are cached by that hash (`cached_build`): written atomically, safe when several runs build at once.
"""
from __future__ import annotations

import functools
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
from pathlib import Path
from xml.etree import ElementTree

from .archive import write_zip
from .build_cache import cached
from .description import model_description
from .layout import header, layout
from .registry import entry, make_block
from .toolchain import NativeUnavailable, cache_dir, compiler

ROOT = Path(__file__).resolve().parents[1]
CFLAGS = ("-O2", "-std=c99", "-fPIC", "-shared", "-fvisibility=hidden", "-fno-fast-math", "-ffp-contract=off",
          "-Wall")
LIBS = ("-lm",)
# the tests' build of a model: AddressSanitizer and UBSan, every finding fatal (the hosts that load it
# are built with the same flags, so that the sanitizers' runtime comes first)
SANITIZE = ("-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer")
# C files every model links: the model API's helpers, Python's text rules, the shared checks, the file reader
COMMON = ("models/model_support.c", "models/model_common.c", "models/py_text.c", "models/text_file.c")
# a kernel (components/native/<x>.c) sits in the flat sources/ as kernel_<x>.c: its model may share its name
KERNEL_PREFIX = "kernel_"
GENERATION_TOOL = "quadload fmus (native C model)"     # modelDescription's generationTool: one of ours
LOG_CATEGORIES = {
    "logStatusWarning": "warnings (e.g. a cable in compression)",
    "logStatusDiscard": "a rejected step and why",
    "logStatusError": "errors: bad parameters, bad calls",
    "logStatusFatal": "never used: every failure leaves the instance usable or resettable",
}


def fmi_headers() -> Path:
    """The FMI 2.0 headers that the installed fmpy ships."""
    import fmpy
    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise NativeUnavailable(f"fmpy's FMI headers are not at {path}; reinstall fmpy")
    return path


def platform_folder() -> str:
    if sys.platform.startswith("linux") and sys.maxsize > 2**32:
        return "linux64"
    if sys.platform == "darwin":
        return "darwin64"
    if sys.platform == "win32":
        return "win64" if sys.maxsize > 2**32 else "win32"
    raise NativeUnavailable(f"no FMI 2.0 platform name for {sys.platform} ({platform.machine()})")


def library_suffix() -> str:
    return {"darwin64": ".dylib", "win64": ".dll", "win32": ".dll"}.get(platform_folder(), ".so")


def source_files(name: str, root: Path = ROOT) -> dict[str, bytes]:
    """sources/ of the FMU `name` (file name -> bytes), the generated layout included.

    Kept per process for the same registry entry and the same C files (their sizes and times):
    writing the modelDescription and the layout costs up to 60 ms, and every run asks for it."""
    e = entry(name)
    if e.native is None:
        raise KeyError(f"{name} has no native model in fmus/registry.py")
    c_files = sorted(p for folder in (root / "components" / "native", root / "fmus" / "native")
                     for p in folder.rglob("*") if p.suffix in (".c", ".h"))
    seen = tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in c_files)
    return dict(_source_files(name, root, repr(e), seen))


@functools.lru_cache(maxsize=256)
def _source_files(name: str, root: Path, entry_repr: str, seen: tuple) -> dict[str, bytes]:
    e = entry(name)
    model, defines, links = e.native.model, e.native.defines, e.native.links
    native = root / "components" / "native"
    layer = root / "fmus" / "native"
    files = [layer / "fmi2.c", layer / "instance.c", layer / "resource_uri.c", native / "models" / f"{model}.c",
             *(native / rel for rel in COMMON + links)]
    headers = sorted(native.glob("*.h")) + sorted((native / "models").glob("*.h")) + sorted(layer.glob("*.h"))
    out = {}
    for path in files + headers:
        file = KERNEL_PREFIX + path.name if path.suffix == ".c" and path.parent == native else path.name
        if file in out:
            raise ValueError(f"two source files are named {file}: sources/ is flat")
        out[file] = path.read_bytes()
    block = make_block(name)
    text = header(layout(block.interface, e.kwargs.get("n")), f"{model}.h")
    h = hashlib.sha256(repr((CFLAGS, defines)).encode())
    for file in sorted(out):
        h.update(file.encode() + b"\0" + out[file] + b"\0")
    h.update(text.encode())
    # the modelDescription too (without its GUID): units, descriptions and annotations, which the layout
    # leaves out, and the writer's own changes make another FMU, so the cache and fmu_dir's check see them
    h.update(ElementTree.tostring(_description(name, block, "", out)))
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"quadload-native:{name}:{h.hexdigest()}"))
    config = [f"#define QL_GUID \"{{{guid}}}\""] + [f"#define {d} 1" for d in defines]
    out["model_layout.h"] = text.replace("#define QL_MODEL_LAYOUT_H\n", "#define QL_MODEL_LAYOUT_H\n\n"
                                         + "\n".join(config) + "\n", 1).encode()
    return out


def guid_of(sources: dict[str, bytes]) -> str:
    line = next(x for x in sources["model_layout.h"].decode().splitlines() if x.startswith("#define QL_GUID"))
    return line.split('"')[1].strip("{}")


def compile_binary(name: str, sources: dict[str, bytes], dest: Path, units=None, flags: tuple = ()) -> Path:
    """Compile `sources` into dest (a shared library exporting the fmi2 functions); units: the
    translation units, default every .c file (a file that includes another names fewer); flags
    after CFLAGS (SANITIZE)."""
    with tempfile.TemporaryDirectory(prefix=f"quadload_{name}_") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for file, data in sources.items():
            (src / file).write_bytes(data)
        c_files = sorted(units if units is not None else (f for f in sources if f.endswith(".c")))
        # compiled from the folder by bare names: the binary holds no path of this machine
        cmd = [compiler(), *CFLAGS, *flags, f"-I{fmi_headers()}", "-I.", "-o", "out.so", *c_files, *LIBS]
        r = subprocess.run(cmd, cwd=src, capture_output=True, text=True)
        if r.returncode:
            raise NativeUnavailable(f"compiling the {name} FMU failed:\n{r.stderr.strip()}")
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src / "out.so", dest)
    return dest


def _description(name: str, block, guid: str, sources: dict):
    """The modelDescription element of the native FMU `name` built from `sources`."""
    c_files = tuple(sorted(f for f in sources if f.endswith(".c")))
    return model_description(block.interface, name, guid, LOG_CATEGORIES, GENERATION_TOOL,
                             needs_execution_tool=False, source_files=c_files)


def fmu_entries(name: str, root: Path = ROOT) -> dict[str, bytes]:
    sources = source_files(name, root)
    with tempfile.TemporaryDirectory() as tmp:
        binary = compile_binary(name, sources, Path(tmp) / "fmu.so").read_bytes()
    md = _description(name, make_block(name), guid_of(sources), sources)
    ElementTree.indent(md, space="\t")
    entries = {"modelDescription.xml": b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(md) + b"\n",
               f"binaries/{platform_folder()}/{name}{library_suffix()}": binary}
    entries.update({f"sources/{f}": data for f, data in sources.items()})
    return entries


def build_hash(name: str, root: Path = ROOT) -> str:
    """What a cached FMU is keyed by: its sources (whose GUID hashes them), compiler and platform."""
    h = hashlib.sha256(guid_of(source_files(name, root)).encode())
    h.update(repr((compiler(), platform_folder(), platform.machine(), LIBS)).encode())
    return h.hexdigest()[:16]


def build_native(name: str, out: Path, root: Path = ROOT) -> Path:
    """out/<name>.fmu, from the build cache when the same sources were built before."""
    built = cached_build(name, root)
    return _atomically(out / f"{name}.fmu", lambda tmp: shutil.copyfile(built, tmp))


def _atomically(dest: Path, write) -> Path:
    """write(path) into a temporary file beside dest, then renamed onto it: readers see all or nothing."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", dir=dest.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, dest)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return dest


def fmu_cache() -> Path:
    return cache_dir().parent / "fmus"


def cached_build(name: str, root: Path = ROOT) -> Path:
    """The cached FMU of these sources, built now if there is none: atomically, and once when several
    processes ask at the same time (fmus/build_cache.py)."""
    path = fmu_cache() / f"{name}_{build_hash(name, root)}.fmu"
    return cached(path, lambda dest: write_zip(dest, fmu_entries(name, root)))


def cached_library(name: str, sources: dict[str, bytes], units=None, flags: tuple = ()) -> Path:
    """A shared library of `sources` (flat, as an FMU's sources/; translation units `units`, default
    every .c file) in the build cache beside the FMUs, keyed by their hash, the flags, the compiler and
    the platform."""
    units = sorted(units if units is not None else (f for f in sources if f.endswith(".c")))
    h = hashlib.sha256(repr((CFLAGS, flags, LIBS, compiler(), platform_folder(), platform.machine(), units)).encode())
    for file in sorted(sources):
        h.update(file.encode() + b"\0" + sources[file] + b"\0")
    path = fmu_cache().parent / "libraries" / f"{name}_{h.hexdigest()[:16]}{library_suffix()}"
    return cached(path, lambda dest: _atomically(dest, lambda tmp: compile_binary(name, sources, tmp, units, flags)))


def sanitized_binary(name: str, root: Path = ROOT) -> Path:
    """The binary of the FMU `name` built from its own sources/ with SANITIZE, in the build cache."""
    return cached_library(f"{name}_sanitized", source_files(name, root), flags=SANITIZE)
