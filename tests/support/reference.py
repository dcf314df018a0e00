"""The reference's output groups, its bound and the random trajectories that hold the C model to
Trajectory.evaluate."""
from __future__ import annotations

import numpy as np

from components.control.reference import HEADINGS, POS_NAMES, RATE_NAMES, TRAJECTORIES
from components.interface import mat, vec


# -- the C model against numpy (tests/fmus/test_native_reference.py) -------------------------------------
# Both run the same Taylor arithmetic in the same order; they differ where numpy's libm (sin, cos,
# arctan2) or its matrix-product summation differ from C's: by rounding. The tolerance on an output
# of derivative order k (x, R: 0 ... s, dddOmega: 4) is TOL U times its scale, U = 2.2e-16:
#   position:  L (1 + W)^k, L = 1 + max |x_d| (the size of the terms), W the fastest rate of the
#              trajectory: max |psi'|, the path's angular rate (0.4 pi for paper, |speed| / radius for
#              circle), 1 / ramp_time (the warped clock's derivatives grow as ramp_time^-k);
#   heading:   (1 + W)^k for Omega ... dddOmega (psi's derivatives: sums of terms ~ W^k that cancel
#              to 0 on a steady circle), 1 + 2 pi + |yaw| for R (cos, sin of psi = atan2 + yaw + the
#              smooth start's heading turn, |turn| <= pi).
# Measured max over 1000 seeded trajectories (seeds 0-999, 105 times each, random ramp_from_yaw): 6.9 U
# (dddOmega); the position derivatives came out bitwise equal. TOL = 64 is 9 times that.
TOL = 64
U = np.finfo(float).eps
GROUPS = [(n, vec(f"ref.{n}")) for n in POS_NAMES] + [("R", mat("ref.R"))] + [(n, vec(f"ref.{n}")) for n in RATE_NAMES]


def random_trajectory(rng) -> dict:
    """Parameters of a random trajectory: any kind and heading (some refused), smooth start or not."""
    p = {"trajectory": str(rng.choice(TRAJECTORIES)), "heading": str(rng.choice(HEADINGS)),
         "yaw": float(rng.uniform(-4.0, 4.0)), "radius": float(rng.uniform(0.2, 5.0)),
         "speed": float(rng.uniform(-3.0, 3.0)), "ramp_time": float(rng.choice([0.0, rng.uniform(0.1, 5.0)]))}
    direction = rng.normal(size=3) if rng.random() < 0.8 else np.array([0.0, 0.0, rng.normal()])  # vertical: no tangent
    vectors = {"center": rng.normal(size=3) * 3.0, "direction": direction}
    if rng.random() < 0.5:
        p["ramp_from_point"] = True
        vectors["ramp_from"] = rng.normal(size=3) * 3.0
    p["ramp_from_yaw"] = float(rng.uniform(-4.0, 4.0))
    p.update({f"{name}[{i}]": float(x) for name, v in vectors.items() for i, x in enumerate(v, 1)})
    return p


def scales(params: dict, ref: np.ndarray) -> np.ndarray:
    T = params["ramp_time"]
    path_rate = {"paper": 0.4 * np.pi, "circle": abs(params["speed"]) / params["radius"]}.get(params["trajectory"], 0.0)
    W = max(np.max(np.abs(ref[:, 6])), 1.0 / T if T > 0 else 0.0, path_rate)      # ref[:, 6]: Omega
    L = 1.0 + np.max(np.abs(ref[:, 0]))
    return np.array([L * (1.0 + W)**k for k in range(5)] + [1.0 + 2.0 * np.pi + abs(params["yaw"])]
                    + [(1.0 + W)**k for k in range(1, 5)])
