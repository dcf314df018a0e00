"""Build the registered FMUs: ``python -m fmus.build --out DIR [--only NAME ...] [--quadrotors N ...]
[--flavour native|python] [--platforms host|all|installed|LIST] [--sanitized]``.

native (default): the component's C model behind the FMI 2.0 C layer, with its sources
(fmus/native_build.py); what other tools import. python: pythonfmu around the Python block
(fmus/python_build.py), the way to change the physics in Python and still export it. Both write
DIR/<Name>.fmu, byte-reproducible. A native FMU carries the binary of this machine's platform and,
with --platforms, those of others (fmus/platforms.py: win64, aarch64-linux, cross-compiled).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .platforms import PLATFORMS, parse as parse_platforms
from .registry import FMUS, QUADROTOR_MODELS, QUADROTORS, known, model_name
from .toolchain import NativeUnavailable

FLAVOURS = ("native", "python")
ROOT = Path(__file__).resolve().parents[1]


def build_one(name: str, out: Path, root: Path = ROOT, flavour: str = "native", targets: tuple[str, ...] = ()) -> Path:
    """Build out/<name>.fmu of the given flavour from the sources under `root`; a native one with
    binaries for this machine and the platforms `targets`."""
    if flavour not in FLAVOURS:
        raise ValueError(f"flavour must be one of {', '.join(FLAVOURS)}, got {flavour!r}")
    if flavour == "native":
        from .native_build import build_native
        return build_native(name, Path(out), root, targets)
    from .python_build import build_one as build_python
    return build_python(name, Path(out), root)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fmus.build", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="directory for the .fmu files")
    ap.add_argument("--only", nargs="+", metavar="NAME",
                    help=f"build only these (default: all of {', '.join(FMUS)}; also <model>_n3 .. _n8 of "
                         f"{', '.join(QUADROTOR_MODELS)} for 3 to 8 quadrotors)")
    ap.add_argument("--quadrotors", nargs="+", type=int, choices=QUADROTORS, default=[], metavar="N",
                    help=f"also the models of {', '.join(QUADROTOR_MODELS)} for N quadrotors (N from "
                         f"{QUADROTORS.start} to {QUADROTORS.stop - 1}; those of 4 are the plain ones)")
    ap.add_argument("--flavour", choices=FLAVOURS, default="native",
                    help="native: C model, no Python needed (default); python: pythonfmu around the Python block")
    ap.add_argument("--platforms", default="host", metavar="LIST",
                    help="native: the platforms to carry binaries for: host (this machine's, the default), all, "
                         "installed (those whose cross compiler is here), or a list such as linux64,win64 "
                         f"(known: {', '.join(PLATFORMS)})")
    ap.add_argument("--sanitized", action="store_true",
                    help="also build the binary of each registered model (not those sized by --quadrotors) with "
                         "AddressSanitizer and UBSan into the build cache (what the tests' hostile-input campaign loads)")
    args = ap.parse_args(argv)
    unknown = [n for n in args.only or () if not known(n)]
    if unknown:
        ap.error(f"--only: no FMU named {', '.join(unknown)}; registered: {', '.join(FMUS)}")
    try:
        targets = () if args.platforms == "host" else parse_platforms(args.platforms)
    except NativeUnavailable as e:
        ap.error(str(e))
    args.out.mkdir(parents=True, exist_ok=True)
    failed = []
    sized = [model_name(base, n) for n in args.quadrotors for base in QUADROTOR_MODELS]
    for name in dict.fromkeys([*(args.only or FMUS), *sized]):
        try:
            print(build_one(name, args.out, flavour=args.flavour, targets=targets))
            if args.sanitized and args.flavour == "native" and name in FMUS:
                from .native_build import sanitized_binary
                print(sanitized_binary(name))
        except Exception as e:  # build the others, then fail
            failed.append(name)
            print(f"{name}: build failed: {type(e).__name__}: {e}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
