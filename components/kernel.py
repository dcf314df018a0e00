"""The `kernel` parameter: which implementation of a component runs, chosen once by its host.

The direct backend runs the C model for any value but "numpy", which runs the Python block (the
readable oracle the C is tested against); a native FMU contains the C model only and refuses
"numpy"; a python-flavour FMU contains the block only and refuses "native" (numpy_only). A block
checks the value and computes with numpy whatever it says.
"""
from __future__ import annotations

import functools
from dataclasses import replace

from .errors import ParameterError
from .interface import Variable

KERNELS = ("native", "numpy")
ORACLE = "numpy"
KERNEL_DOC = ("which implementation computes the steps: 'native' (compiled C, components/native/) or "
              "'numpy' (the reference implementation; same results to rounding)")
NATIVE_ABSENT = ('a python-flavour FMU computes with its Python block only; for kernel = "native" build the '
                 "native flavour (python -m fmus.build --flavour native)")


def kernel_variable(default: str = "native") -> Variable:
    return Variable("kernel", "parameter", default, "", KERNEL_DOC, "String")


def check_kernel(value) -> str:
    if value not in KERNELS:
        raise ParameterError("kernel", f"{value!r} is not one of {', '.join(KERNELS)}")
    return value


def numpy_only(block):
    """`block` as a python-flavour FMU holds it: a `kernel` parameter starts at "numpy", the one
    implementation there, and "native" is refused at initialisation, naming the flavour that has it."""
    iface = block.interface
    if "kernel" not in iface:
        return block
    block.interface = replace(iface, variables=tuple(replace(v, start=ORACLE) if v.name == "kernel" else v
                                                     for v in iface.variables))
    block.values["kernel"] = ORACLE
    block.__class__ = _numpy_only(type(block))
    return block


@functools.lru_cache(maxsize=None)
def _numpy_only(cls):
    def setup(self, start_time):
        if self.values["kernel"] == "native":
            raise ParameterError("kernel", NATIVE_ABSENT)
        cls.setup(self, start_time)
    return type(cls.__name__, (cls,), {"setup": setup, "__module__": cls.__module__, "__qualname__": cls.__qualname__})
