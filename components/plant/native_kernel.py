"""The compiled twin of the Cartesian integrator: components/native/plant.c through ctypes.

CartesianIntegrator(kernel="native") holds one PlantKernel. It owns what the C side reads and
writes besides the integrator's state buffer, all float64 and allocated once, with their addresses
cached (an `arr.ctypes.data` costs ~1 us, a call ~0.5 us):

  prm   the plant's constants: n, order, m_L, m_Q, k, c, L, g, tension_only,
        the Yoshida weights w1, w2, then the arrays I ((n+1) x 3, principal inertias), V_L, V_Q
        (principal axes), r (n x 3, load principal frame), e3_Q, g_vec, r_body (n x 3, p.r),
        J_L, J_Q (what cartesian.py computes from PlantParams once, eigenvectors included);
  u     the inputs f (n), M (n x 3), F_d, M_d, then the step's sub-step hs and count m (the
        Python side computes them with CartesianIntegrator.substeps, as the numpy step does);
  work  scratch;
  out   the block's outputs in its order (_PlantBlock._out_names), then the largest rotation
        error max |R^T R - I| over the bodies and unit error max ||q| - 1| over the cables.

The state is the integrator's buffer (x_L, v_L, x_Q, v_Q, R, Pi), so bodies(), hidden() and
restore() serve both kernels.
"""
from __future__ import annotations

import numpy as np

from .. import native

PLANT_BAD_PARAMS, PLANT_SINGULAR, PLANT_BAD_INPUT, PLANT_NOT_FINITE = 1, 2, 3, 4


def _preload() -> None:
    """Load the library at import. native.library reads plant.c beside it to find the library, and
    in an FMU that folder is the host's extraction of whichever FMU imported the (shared) bundle
    first, which hosts such as fmpy delete after its run while the interpreter and this module
    live on: a Plant initialised later in the process (after a PlantReduced, which never loads the
    kernel) would find neither. The bundle imports every module while its folder exists, so the
    library is loaded (and cached by native.library) now. Without a compiler the error waits for
    an instance that asks for kernel = "native"."""
    try:
        native.library("plant")
    except (native.NativeUnavailable, OSError):
        pass


_preload()


class NonFiniteInput(ValueError):
    """plant_step refused a NaN or infinite input, and left the state as it was."""


def failure(code: int) -> Exception:
    """The exception for plant.c's return value `code` (what the numpy path raises, where it raises)."""
    if code == PLANT_SINGULAR:
        return np.linalg.LinAlgError("Singular matrix")    # numpy.linalg.solve's words
    if code == PLANT_BAD_INPUT:
        return NonFiniteInput("the plant's inputs must be finite")
    return RuntimeError(f"components/native/plant.c: failure code {code} (parameters not of a plant?)")


class PlantKernel:
    def __init__(self, it, yoshida):
        p, n = it.p, it.p.n
        sizes = np.array([n, 0.0, 0.0, 0.0, 0.0])
        code = native.function("plant", "plant_sizes", 1)(native.pointer(sizes))
        if code:
            raise failure(code)
        n_prm, n_state, n_work, n_out = (int(x) for x in sizes[1:])
        self.prm = np.concatenate([
            [n, it.order, p.m_L, p.m_Q, p.k, p.c, p.L, p.g, float(p.tension_only),
             yoshida[0], yoshida[1]],
            it.I.ravel(), it.V_L.ravel(), it.V_Q.ravel(), it.r.ravel(), it.e3_Q, it.g_vec, p.r.ravel(),
            p.J_L.ravel(), p.J_Q.ravel()])
        if self.prm.size != n_prm or it.state.size != n_state:
            raise RuntimeError("components/native/plant.c and components/plant/native_kernel.py disagree "
                               f"on the buffer sizes ({self.prm.size}/{n_prm}, {it.state.size}/{n_state})")
        self.n = n
        self.n_in = 4 * n + 6
        self.u = np.zeros(self.n_in + 2)
        self.work = np.zeros(n_work)
        self.out = np.zeros(n_out)
        self.outputs = self.out[:-2]          # the block's values, in its order
        self.state = it.state
        prm, u, s, w, o = (native.pointer(a) for a in (self.prm, self.u, it.state, self.work, self.out))
        step, publish = native.function("plant", "plant_step", 4), native.function("plant", "plant_publish", 5)
        self._step = lambda: step(prm, u, s, w)
        self._publish = lambda: publish(prm, u, s, w, o)

    def pack(self, u) -> None:
        """Copy an Inputs into the input buffer."""
        n = self.n
        self.u[:n] = u.f
        self.u[n:4 * n] = np.ravel(u.M)
        self.u[4 * n:4 * n + 3] = u.F_d
        self.u[4 * n + 3:4 * n + 6] = u.M_d

    def step(self, u, m: int, h: float) -> None:
        """m sub-steps of h / m with the inputs u (an Inputs, or this kernel's buffer `u`, filled)."""
        if u is not self.u:
            self.pack(u)
        self.u[-2] = h / m
        self.u[-1] = m
        code = self._step()
        if code:
            raise failure(code)

    def publish(self) -> bool:
        """Fill `out` from the state and the inputs in the buffer; whether `outputs` are all finite."""
        code = self._publish()
        if code and code != PLANT_NOT_FINITE:
            raise failure(code)
        return not code

    def on_manifold(self, tol: float) -> bool:
        """Whether `publish` found every rotation and cable direction within tol (False for NaN)."""
        return bool(self.out[-2] <= tol and self.out[-1] <= tol)
