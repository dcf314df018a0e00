"""The LoadController FMU against its block: the step and the worst deviation on group scales
(fmus/test_native_load_controller.py)."""
from __future__ import annotations

import numpy as np

from components.control.load_block import OUTPUTS, _names


N = 4
STEP = 1e-3


def worst(got: dict, oracle: dict, n: int = N) -> float:
    """max over the output groups of |got - oracle| / the group's scale in the oracle (inf: a group that
    the oracle has zero is not zero); n cables."""
    out = 0.0
    for name, shape, _, _ in OUTPUTS:
        names = _names(name, shape, n)
        x, y = np.array([got[k] for k in names]), np.array([oracle[k] for k in names])
        scale, dev = np.max(np.abs(y)), np.max(np.abs(x - y))
        out = max(out, dev / scale if scale else (0.0 if dev == 0 else np.inf))
    return out
