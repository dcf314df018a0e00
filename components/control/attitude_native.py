"""The AttitudeController's compiled kernel (components/native/attitude.c): buffers and calls.

One `AttitudeKernel` per controller holds the four float64 buffers the C functions work on, laid out
as attitude.c's enums say (checked against its `attitude_layout` when the library loads, at import:
kernels.py says why):
  params   k_R, k_Omega, eps, tau_d, f_min, f_max, M_max, u_min, the rotation tolerance, PARALLEL_TOL,
           the normalized heading b1 (3), J_Q (9, row-major); written once;
  state    two memories, `before` then `mem` (the numpy law's memory dicts), each
           t, samples, R_d (9), Omega_d (3), dOmega_d (3), b3 (3); samples = 0 is the initial memory
           (t and R_d None there);
  inputs   the clock, u (3), quad.R (9, row-major), quad.Omega (3);
  out      quad.f, quad.M (3), e_R (3), e_Omega (3), b3_d (3).
The buffers' addresses are taken once: a call costs the ctypes call (~0.5 us), not ~1 us per
array address. `inputs` is also seen as a ctypes array, whose slice assignment from a tuple of
floats is the cheapest way in.
"""
from __future__ import annotations

import ctypes
from itertools import accumulate

import numpy as np

from .. import native
from ..manifold import MANIFOLD_TOL
from .kernels import Preloaded

N_PARAMS, N_MEMORY, N_INPUTS, N_OUT = 22, 20, 16, 13
OK, NONFINITE, OFF_MANIFOLD = 0, 1, 2      # attitude_step's return codes
# attitude.c flags quad.R for manifold_problem (numpy, which decides and words the message) a little
# inside MANIFOLD_TOL: the two max |R^T R - I| differ by rounding (~1e-16), far below this margin
ROTATION_FLAG_TOL = MANIFOLD_TOL - 1e-12
MEMORY_FIELDS = (("t", 1), ("samples", 1), ("R_d", 9), ("Omega_d", 3), ("dOmega_d", 3), ("b3", 3))
AT = dict(zip((name for name, _ in MEMORY_FIELDS), accumulate((n for _, n in MEMORY_FIELDS[:-1]), initial=0)))


LIBRARY = Preloaded("attitude", [N_PARAMS, 2 * N_MEMORY, N_INPUTS, N_OUT],
                    {"attitude_step": 4, "attitude_law": 4, "attitude_at_desired": 4})


class AttitudeKernel:
    """attitude.c for one controller: its buffers, their addresses, its calls."""

    def __init__(self, a, b1: np.ndarray, parallel_tol: float):
        """a: the AttitudeParams; b1: the law's normalized heading."""
        self.params = np.array([a.k_R, a.k_Omega, a.eps, a.tau_d, a.f_min, a.f_max, a.M_max, a.u_min,
                                ROTATION_FLAG_TOL, parallel_tol, *b1, *np.asarray(a.J_Q, dtype=float).ravel()])
        self.state = np.zeros(2 * N_MEMORY)          # the initial memories: samples = 0, b3 = e3
        self.state[[AT["b3"] + 2, N_MEMORY + AT["b3"] + 2]] = 1.0
        self._inputs = np.zeros(N_INPUTS)
        self.out = np.zeros(N_OUT)
        self.inputs = (ctypes.c_double * N_INPUTS).from_address(native.pointer(self._inputs))
        self._args = tuple(native.pointer(x) for x in (self.params, self.state, self._inputs, self.out))
        f = LIBRARY.get()
        self._step, self._law, self._at_desired = f["attitude_step"], f["attitude_law"], f["attitude_at_desired"]

    def step(self) -> int:
        """The sample rule, the differentiator and the law on `inputs`: OK, NONFINITE or OFF_MANIFOLD."""
        return self._step(*self._args)

    def law(self) -> None:
        """After OFF_MANIFOLD: the law for quad.R and quad.Omega as they are."""
        self._law(*self._args)

    def at_desired(self) -> None:
        """After OFF_MANIFOLD: the law for the quadrotor at its desired attitude, not turning."""
        self._at_desired(*self._args)

    def R(self) -> np.ndarray:
        return self._inputs[4:13].reshape(3, 3).copy()

    def memories(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of `before` and `mem`."""
        return self.state[:N_MEMORY].copy(), self.state[N_MEMORY:].copy()

    def restore(self, before, mem) -> None:
        self.state[:N_MEMORY] = before
        self.state[N_MEMORY:] = mem


def memory_dict(m: np.ndarray) -> dict:
    """A memory of the kernel's state as the numpy law's memory dict (AttitudeLaw.initial_memory)."""
    out = {name: m[AT[name]:AT[name] + n].copy() if n > 1 else float(m[AT[name]]) for name, n in MEMORY_FIELDS}
    out["R_d"] = out["R_d"].reshape(3, 3)
    out["samples"] = int(out["samples"])
    if out["samples"] == 0:
        out["t"] = out["R_d"] = None
    return out
