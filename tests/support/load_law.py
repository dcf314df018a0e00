"""The load controller's C law against the numpy law: its bound and random inputs
(components/test_control_load_native.py)."""
from __future__ import annotations

import numpy as np

from components.interface import mat, vec
from components.manifold import E3, expm_so3, normalize


RTOL = 1e-12
SCENARIO_GAINS = dict(k_x=20.0, k_v=20.0, k_R=20.0, k_Omega=20.0, k_q=900.0, k_omega=60.0)  # paper_nominal's


def random_inputs(rng, n: int) -> dict:
    """Every input: a reference turning about every axis with every derivative non-zero, the load
    within ~0.3 m / 0.3 rad of it, swinging cables (omega_j not tangent: the law takes any)."""
    d = {}

    def put(names, x):
        d.update(zip(names, np.ravel(x).tolist()))
    x, v, R = rng.normal(0, 2, 3), rng.normal(0, 1, 3), expm_so3(rng.normal(0, 1, 3))
    put(vec("ref.x"), x)
    put(vec("ref.v"), v)
    put(mat("ref.R"), R)
    for k, scale in (("a", 2), ("j", 5), ("s", 20), ("Omega", 0.5), ("dOmega", 1), ("ddOmega", 2), ("dddOmega", 5)):
        put(vec(f"ref.{k}"), rng.normal(0, scale, 3))
    put(vec("load.x"), x + rng.normal(0, 0.3, 3))
    put(vec("load.v"), v + rng.normal(0, 0.5, 3))
    put(mat("load.R"), R @ expm_so3(rng.normal(0, 0.3, 3)))
    put(vec("load.Omega"), rng.normal(0, 0.5, 3))
    put(vec("load.a"), rng.normal(0, 2, 3))
    put(vec("load.dOmega"), rng.normal(0, 2, 3))
    for j in range(1, n + 1):
        put(vec(f"cable[{j}].q"), normalize(-E3 + 0.4 * rng.normal(size=3)))
        put(vec(f"cable[{j}].omega"), rng.normal(0, 1, 3))
    return d
