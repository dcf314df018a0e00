"""A run of the Plant block or its native FMU, row by row, for the comparisons of
fmus/test_native_plant.py."""
from __future__ import annotations

import numpy as np

from support.native_oracle import set_initial_state, set_inputs
from support.plant_cases import random_inputs
from support.plant import plant_params


H = 2e-3
STEPS = 150


def run(target, row, prm, state, seed, n=4) -> np.ndarray:
    """Outputs after initialisation and after each of STEPS steps under random inputs near hover."""
    p = plant_params(prm, n)
    rng = np.random.default_rng(seed)
    target.set("init.load.x[3]", 2.0)
    for k, v in prm.items():
        target.set(k, v)
    set_initial_state(target, state)
    u = random_inputs(p, rng)
    set_inputs(target, u)
    target.initialize(0.0)
    rows = [row()]
    for i in range(STEPS):
        set_inputs(target, u)
        target.step(i * H, H)
        rows.append(row())
        u = random_inputs(p, rng)
    return np.array(rows)
