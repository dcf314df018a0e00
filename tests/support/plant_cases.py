"""Initial states and input sequences shared by the plant tests."""
from __future__ import annotations

import numpy as np

from components.manifold import expm_so3, normalize
from components.plant.params import PlantParams
from components.plant.state import CoordState, Inputs


def excited_state(p: PlantParams, seed: int = 0, stretch: float = 0.01) -> CoordState:
    """Swinging, spinning, stretched: every mode of the plant starts with some energy."""
    rng = np.random.default_rng(seed)
    n = p.n
    q = normalize(np.tile([0.0, 0.0, -1.0], (n, 1)) + 0.2 * rng.standard_normal((n, 3)))
    return CoordState(
        x_L=np.array([0.1, 0.2, 2.5]), v_L=0.3 * rng.standard_normal(3),
        R_L=expm_so3(0.3 * rng.standard_normal(3)), Omega_L=0.5 * rng.standard_normal(3),
        q=q, omega=0.5 * rng.standard_normal((n, 3)),
        l=p.L + stretch * rng.standard_normal(n), dl=0.05 * rng.standard_normal(n),
        R_Q=np.array([expm_so3(0.2 * rng.standard_normal(3)) for _ in range(n)]),
        Omega_Q=rng.standard_normal((n, 3)))


def hover_state(p: PlantParams, z: float = 2.0) -> CoordState:
    n = p.n
    return CoordState(np.array([0.0, 0.0, z]), np.zeros(3), np.eye(3), np.zeros(3),
                      np.tile([0.0, 0.0, -1.0], (n, 1)), np.zeros((n, 3)), np.full(n, p.L), np.zeros(n),
                      np.tile(np.eye(3), (n, 1, 1)), np.zeros((n, 3)))


def random_inputs(p: PlantParams, rng: np.random.Generator) -> Inputs:
    """Bounded random inputs around hover."""
    f = (p.m_Q + p.m_L / p.n) * p.g * (1 + 0.2 * rng.uniform(-1, 1, p.n))
    return Inputs(f, 0.01 * rng.uniform(-1, 1, (p.n, 3)), 0.5 * rng.uniform(-1, 1, 3), 0.2 * rng.uniform(-1, 1, 3))


def smooth_inputs(p: PlantParams, t: float) -> Inputs:
    """Hover thrust with slow sinusoids, and small moments that tilt the quadrotors."""
    j = np.arange(1, p.n + 1)
    f = (p.m_Q + p.m_L / p.n) * p.g * (1 + 0.1 * np.sin(2 * t + j))
    M = np.zeros((p.n, 3))
    M[:, 0] = 2e-3 * np.sin(1.5 * t + j)
    M[:, 1] = 2e-3 * np.cos(1.3 * t + 2 * j)
    return Inputs(f, M, np.zeros(3), np.zeros(3))
