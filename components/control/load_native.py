"""The LoadController's compiled kernel (components/native/load.c): its parameter vector and buffers.

One instance per block: the buffers are allocated once and their addresses cached, so an evaluate
is one ctypes call (~0.5 us) after the inputs are copied in. The input and output buffers are ctypes
arrays, because assigning a tuple of floats to one (and reading one back as a list) is the cheapest
copy between a dict of Python floats and C; numpy views of them serve the failure paths.
Copies (copy.deepcopy of the block, as the FMU adapter makes in Initialization Mode; pickling)
rebuild the buffers from the law: a copy never shares, or points into, the original's memory.
"""
from __future__ import annotations

import ctypes

import numpy as np

from .. import native
from ..interface import mat, vec
from ..manifold import MANIFOLD_TOL
from .load import ACCEL_SOURCES, GAIN_NAMES, MU_MIN, LoadLaw
from .reference import POS_NAMES, RATE_NAMES

# load.c's return codes
OK, INPUT_NOT_FINITE, OFF_MANIFOLD, OUTPUT_NOT_FINITE, BAD_LAYOUT = range(5)
# load.c's output groups, in its order (LoadController checks OUTPUTS against it)
OUTPUT_GROUPS = ("u", "q_d", "w_d", "dw_d", "mu_d", "mu", "e_q", "e_omega",
                 "e_x", "e_v", "e_R", "e_Omega", "F", "M", "a", "dOmega")


def input_names(n: int) -> list[str]:
    """The inputs in the order load.c reads them."""
    names = vec("load.x") + vec("load.v") + mat("load.R") + vec("load.Omega") + vec("load.a") + vec("load.dOmega")
    for j in range(1, n + 1):
        names += vec(f"cable[{j}].q") + vec(f"cable[{j}].omega")
    for k in POS_NAMES:
        names += vec(f"ref.{k}")
    names += mat("ref.R")
    for k in RATE_NAMES:
        names += vec(f"ref.{k}")
    return names


def parameter_vector(law: LoadLaw) -> np.ndarray:
    """load.c's `par`: n, accel_measured, MANIFOLD_TOL, MU_MIN, m_L, m_Q, L, g, gains, J_L, J_inv, r, P_pinv."""
    p = law.p
    head = [p.n, ACCEL_SOURCES.index(law.accel_source), MANIFOLD_TOL, MU_MIN, p.m_L, p.m_Q, p.L, p.g]
    head += [getattr(law.k, g) for g in GAIN_NAMES]
    parts = [np.array(head, dtype=float), p.J_L.ravel(), law.J_inv.ravel(), p.r.ravel(), law.P_pinv.ravel()]
    return np.ascontiguousarray(np.concatenate(parts), dtype=float)


def _buffer(size: int):
    """A zeroed ctypes double array, its numpy view and its address."""
    buf = (ctypes.c_double * size)()
    view = np.ctypeslib.as_array(buf)
    return buf, view, native.pointer(view)


class LoadKernel:
    """load.c bound to one law: `evaluate()` / `law()` on the buffers `inp` -> `out` (codes above)."""

    def __init__(self, law: LoadLaw):
        self.source = law
        self.par = parameter_vector(law)
        sizes = np.zeros(4)
        if native.function("load", "load_sizes", 2)(native.pointer(self.par), native.pointer(sizes)) != OK:
            raise RuntimeError(f"components/native/load.c: no layout for n = {law.p.n} cables")
        n_par, n_in, n_out, n_work = (int(x) for x in sizes)
        if n_par != len(self.par) or n_in != len(input_names(law.p.n)):
            raise RuntimeError("components/native/load.c and components/control/load_native.py disagree on "
                               f"the layouts (par {n_par} vs {len(self.par)}, in {n_in} vs {len(input_names(law.p.n))})")
        self.inp, self.inp_array, in_addr = _buffer(n_in)
        self.out, self.out_array, out_addr = _buffer(n_out)
        self.work = np.zeros(n_work)
        self._args = (native.pointer(self.par), in_addr, out_addr, native.pointer(self.work))
        self._evaluate = native.function("load", "load_evaluate", 4)
        self._law = native.function("load", "load_law", 4)

    def evaluate(self) -> int:
        """The input checks (finite; rotations and unit vectors clearly within MANIFOLD_TOL), then the law."""
        return self._evaluate(*self._args)

    def law(self) -> int:
        """The law alone, on inputs the caller has judged valid."""
        return self._law(*self._args)

    def __reduce__(self):
        return LoadKernel, (self.source,)
