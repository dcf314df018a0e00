"""The cable law, once: a spring-damper along the cable that may be tension-only (slack-able).

Used by the Cartesian stepping (cartesian.py: the explicit kick's tension, the implicit kick), by
the published tensions and accelerations, by the coordinates formulation and by the energies. Its
C twin is components/native/cable.h, operation for operation.
"""
from __future__ import annotations

import numpy as np

from .params import PlantParams


def tension(p: PlantParams, l: np.ndarray, dl: np.ndarray) -> np.ndarray:
    """Spring-damper tension k (l - L) + c dl.

    Bilateral cables (the paper's model) push when compressed. Tension-only cables carry nothing
    while shorter than L and never push, even through their damper.
    """
    T = p.k * (l - p.L) + p.c * dl
    if p.tension_only:
        T = np.where(l > p.L, np.maximum(T, 0.0), 0.0)
    return T


def taut(p: PlantParams, stretch: np.ndarray) -> np.ndarray:
    """Which cables of stretch l - L carry force: all of bilateral ones, the stretched ones else."""
    return stretch > 0 if p.tension_only else np.ones(len(stretch), bool)


def spring(p: PlantParams, stretch: np.ndarray, active: np.ndarray) -> np.ndarray:
    """The spring's part of the tension, k (l - L) on the active cables."""
    return np.where(active, p.k * stretch, 0.0)


def elastic_energy(p: PlantParams, l: np.ndarray) -> float:
    s = l - p.L
    if p.tension_only:
        s = np.maximum(s, 0.0)
    return float(0.5 * p.k * np.sum(s * s))


def kick_implicit(p: PlantParams, stretch: np.ndarray, h: float, W, restart, impulse, rates) -> None:
    """The cables' impulses of a kick over h with the damper at the *new* velocities:
    (I + h c W) dl+ = dl*, with W = G M^-1 G^T (W(): the Delassus matrix) and dl* the rates after the
    spring's impulse (rates()). restart() sets the velocities to the kick's start plus the other
    forces' impulse, impulse(T) applies tensions T over h.

    Tension-only cables: a taut cable whose tension would come out negative is slack for this kick
    (no spring, no damper), and the solve is repeated without it (at most n times).
    """
    active = taut(p, stretch)
    delassus = None
    for _ in range(len(stretch) + 1):
        restart()
        pull = spring(p, stretch, active)
        impulse(pull)
        if p.c == 0.0:
            return
        if delassus is None:
            delassus = W()
        idx = np.flatnonzero(active)
        T_d = np.zeros(len(stretch))
        if len(idx):
            A = np.eye(len(idx)) + (h * p.c) * delassus[np.ix_(idx, idx)]
            T_d[idx] = p.c * np.linalg.solve(A, rates()[idx])
        impulse(T_d)
        if not p.tension_only:
            return
        pushing = active & (pull + T_d < 0)
        if not pushing.any():
            return
        active &= ~pushing
