"""The undamped slack case: the reference's runs, which tests/golden/regenerate.py writes to its golden
file and components/test_plant_native.py holds the C model to."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from components.plant.cartesian import CartesianIntegrator
from components.plant.params import PlantParams
from components.plant.state import to_bodies

from support.plant_cases import excited_state, random_inputs
from support.plant import EPS, cable


H = 2e-3   # the paper scenarios' co-simulation step


def flat_bodies(it) -> np.ndarray:
    """Positions, velocities, attitudes and body rates of an integrator (or the C model), as one array."""
    b = it.bodies()
    return np.concatenate([np.ravel(x) for x in (b.x_L, b.v_L, b.R_L, b.Omega_L, b.x_Q, b.v_Q, b.R_Q, b.Omega_Q)])


# The reference's runs of the undamped slack case, as tests/golden/regenerate.py wrote them: the C model
# runs by default against them; test_numpy_reproduces_the_undamped_slack_golden_runs (slow) runs the
# reference again and holds the C model and the file to it.
UNDAMPED_GOLDEN = Path(__file__).parents[1] / "golden" / "undamped_slack.json"
UNDAMPED_SEEDS = (0, 5)
UNDAMPED_STEPS = 300


def undamped_case(seed):
    """(p, start bodies, the inputs of each step) of the undamped stiff slack case from `seed`."""
    k, _ = cable(0.001)
    p = PlantParams.paper(k=k, c=0.0, tension_only=True)
    rng = np.random.default_rng(seed)
    s = to_bodies(p, excited_state(p, seed=seed, stretch=1e-3))
    return p, s, [random_inputs(p, rng) for _ in range(UNDAMPED_STEPS)]


def undamped_runs(seed, *extra):
    """flat_bodies after the case's steps of the reference, of the reference started with every
    component moved by 4 ulp, and of each integrator made by `extra` (callables of p)."""
    p, s, inputs = undamped_case(seed)
    its = [CartesianIntegrator(p), CartesianIntegrator(p), *(make_it(p) for make_it in extra)]
    for it in its:
        it.load(s)
    its[1].state *= 1 + 4 * EPS * np.random.default_rng(99 + seed).choice([-1.0, 1.0], its[1].state.size)
    for u in inputs:
        for it in its:
            it.step(u, H)
    return [flat_bodies(it) for it in its]
