"""The controllers' compiled kernels (components/native/<name>.c), loaded when their module is imported.

Why at import: components.native loads a library lazily, from beside its source (or from the cache,
under a tag hashed from that source), and an FMU's host may delete the extracted files once the FMU
is loaded (fmus/build.py's bundle imports every module for that reason; FMPy's simulate_fmu deletes
its extraction folder after each run). A library first asked for after that fails, e.g. a second
instance on the native kernel after a first on the numpy one. Loaded at import, the library stays
mapped. Without a compiler (or a writable cache) the import does not fail: kernel = "numpy" still
runs, and kernel = "native" raises the error when a block asks for it.
"""
from __future__ import annotations

import numpy as np

from .. import native


def functions(name: str, sizes: list[int], symbols: dict[str, int]) -> dict:
    """The functions `symbols` (symbol -> number of arguments) of components/native/<name>.c, once
    its `<name>_layout` has written `sizes`, the buffer sizes the Python side lays out."""
    got = np.zeros(len(sizes))
    native.function(name, f"{name}_layout", 1)(native.pointer(got))
    if got.tolist() != list(sizes):
        raise native.NativeUnavailable(f"components/native/{name}.c has buffer sizes {got.tolist()}, "
                                       f"the Python side expects {list(sizes)}")
    return {s: native.function(name, s, n) for s, n in symbols.items()}


class Preloaded:
    """`functions(...)`, called now if it can be, else when first asked for (and then raising)."""

    def __init__(self, name: str, sizes: list[int], symbols: dict[str, int]):
        self._args = (name, sizes, symbols)
        try:
            self._functions = functions(*self._args)
        except (native.NativeUnavailable, OSError):
            self._functions = None

    def get(self) -> dict:
        if self._functions is None:
            self._functions = functions(*self._args)
        return self._functions
