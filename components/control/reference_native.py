"""The Reference block's compiled kernel (components/native/reference.c): buffers and the call.

A `ReferenceKernel` holds the parameter buffer (written once from a Trajectory), a one-element time
buffer and the output buffer, with their addresses taken once; calling it with t returns the 36
outputs in the block's order (reference.c's header says the layout).
"""
from __future__ import annotations

import numpy as np

from .. import native
from ..errors import ParameterError
from .kernels import Preloaded
from .taylor import lift

N_PARAMS, N_OUT = 17, 36


LIBRARY = Preloaded("reference", [N_PARAMS, N_OUT], {"reference_evaluate": 3})   # at import: kernels.py says why


class ReferenceKernel:
    def __init__(self, traj, kinds: tuple):
        """traj: the Trajectory; kinds: the trajectory names in reference.c's order of kinds."""
        fade = traj.ramp_from is not None and traj.ramp_time > 0.0
        offset = np.asarray(traj.ramp_from, dtype=float) - traj.path(lift(0.0, 0))[0].value if fade else np.zeros(3)
        d = np.asarray(traj.direction, dtype=float)
        d = d / np.linalg.norm(d) if traj.kind == "line" else np.zeros(3)
        self.params = np.array([kinds.index(traj.kind), traj.heads_along_tangent, traj.ramp_time, traj.yaw, fade,
                                traj.speed, traj.radius, *traj.center, *d, *offset, traj.heading_offset],
                               dtype=float)
        self._t = np.zeros(1)
        self.out = np.zeros(N_OUT)
        self._args = tuple(native.pointer(x) for x in (self.params, self._t, self.out))
        self._evaluate = LIBRARY.get()["reference_evaluate"]

    def __call__(self, t: float) -> list[float]:
        self._t[0] = t
        if self._evaluate(*self._args):           # REF_BAD_KIND: Trajectory checked it, so a layout mismatch
            raise ParameterError("trajectory", f"reference.c knows no trajectory kind {self.params[0]}")
        return self.out.tolist()
