"""The formulations test's case: the paper's plant with k = 1e3, c = 5, a swinging start, random inputs held
for 10 ms each, and its oracle, the coordinates formulation's ODE (coordinates._derivative, in the
embedding space, where it keeps R on SO(3), q on S^2 and omega tangent by itself) integrated by scipy's
DOP853 at rtol = atol = 1e-12. Measured against rtol 1e-13 and against an RK4 at 1e-4 s it is within
5e-12 after 2 s, 200x inside the test's 1e-9 bound, so any deviation beyond that is the implementation's.
tests/golden/regenerate.py writes the oracle's states at the end of each window to the golden file
components/test_plant_formulations.py compares with; its slow test integrates them again."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from components.manifold import tangent_part
from components.plant.coordinates import _FIELDS as COORD_FIELDS  # the ODE itself, for scipy's integrator
from components.plant.coordinates import _derivative as coordinates_derivative
from components.plant.params import PlantParams
from components.plant.state import CoordState

from support.plant_cases import excited_state, random_inputs

FORMULATION_P = dict(k=1e3, c=5.0)
INPUT_HOLD = 1e-2            # inputs change every 10 ms
SHORT_WINDOW = 10            # intervals (0.1 s): the numpy implementations by default, the full 2 s with -m slow
FULL = 200                   # intervals: 2 s
WINDOWS = (SHORT_WINDOW, FULL)
GOLDEN = Path(__file__).parents[1] / "golden" / "formulations_dop853.json"


def flat(s: CoordState) -> np.ndarray:
    return np.concatenate([np.ravel(getattr(s, f)) for f in COORD_FIELDS])


def unflat(y, like: CoordState) -> CoordState:
    parts, i = [], 0
    for f in COORD_FIELDS:
        shape = np.shape(getattr(like, f))
        n = int(np.prod(shape))
        parts.append(np.asarray(y[i:i + n], dtype=float).reshape(shape))
        i += n
    return CoordState(*parts)


def case():
    """(p, s0, the inputs of each of the FULL intervals)."""
    p = PlantParams.paper(**FORMULATION_P)
    s0 = excited_state(p, seed=2)
    s0.omega = tangent_part(s0.q, s0.omega)
    rng = np.random.default_rng(7)
    return p, s0, [random_inputs(p, rng) for _ in range(FULL)]


def dop853_states() -> dict[int, CoordState]:
    """The oracle's state at the end of each window (intervals -> state)."""
    from scipy.integrate import solve_ivp
    p, s0, inputs = case()
    y, out = flat(s0), {}
    for i, u in enumerate(inputs):
        r = solve_ivp(lambda t, z: flat(coordinates_derivative(p, unflat(z, s0), u, False)[0]),
                      (i * INPUT_HOLD, (i + 1) * INPUT_HOLD), y, method="DOP853", rtol=1e-12, atol=1e-12)
        assert r.success, r.message
        y = r.y[:, -1]
        if i + 1 in WINDOWS:
            out[i + 1] = unflat(y, s0)
    return out


def write_golden() -> None:
    states = dop853_states()
    GOLDEN.write_text(json.dumps({str(k): flat(s).tolist() for k, s in states.items()}, indent=1) + "\n")


def golden_states() -> dict[int, CoordState]:
    """The oracle's states as the golden file holds them (repr floats: bit for bit)."""
    _, s0, _ = case()
    return {int(k): unflat(y, s0) for k, y in json.loads(GOLDEN.read_text()).items()}
