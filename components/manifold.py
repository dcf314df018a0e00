"""Helpers on SO(3) and S^2 (hat/vee, exponential, projections, checks)."""
from __future__ import annotations

import numpy as np

E3 = np.array([0.0, 0.0, 1.0])
_NEXT, _PREV = np.array([1, 2, 0]), np.array([2, 0, 1])  # cross(): component i uses i+1 and i+2
for _a in (E3, _NEXT, _PREV):
    _a.setflags(write=False)


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrix with hat(w) @ v == cross(w, v); works on (..., 3) stacks."""
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def vee(S: np.ndarray) -> np.ndarray:
    """Inverse of hat (uses the skew part, so it tolerates round-off)."""
    S = np.asarray(S, dtype=float)
    return 0.5 * np.stack(
        [S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]],
        axis=-1,
    )


def expm_so3(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula exp(hat(w)), accurate for small angles too."""
    w = np.asarray(w, dtype=float)
    th2 = float(w @ w)
    K = hat(w)
    if th2 < 1e-12:
        a = 1.0 - th2 / 6.0
        b = 0.5 - th2 / 24.0
    else:
        th = np.sqrt(th2)
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    return np.eye(3) + a * K + b * (K @ K)


def axis_rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """Stack of rotations by `angle` (shape (m,)) about body axis `axis`."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    out = np.zeros(angle.shape + (3, 3))
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def project_so3(M: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (polar factor via SVD), works on stacks."""
    U, _, Vt = np.linalg.svd(M)
    D = np.ones(np.shape(M)[:-1])
    D[..., -1] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[..., None, :]) @ Vt


# How far a rotation (max |R^T R - I|) or a unit vector (| |q| - 1 |) may drift: the plant stops
# beyond it, and the controllers refuse inputs beyond it.
MANIFOLD_TOL = 1e-6


def manifold_problem(name: str, x: np.ndarray, kind: str) -> str | None:
    """What is wrong with an input `name` meant to be a rotation (kind "R") or a unit vector
    ("S2"), or None if it is one to MANIFOLD_TOL."""
    x = np.asarray(x, dtype=float)
    if kind == "R":
        x = x.reshape(3, 3)
        err = orthonormality_error(x)
        if err <= MANIFOLD_TOL and np.linalg.det(x) > 0:
            return None
        return f"{name} is not a rotation (max |R^T R - I| = {err:.3g}, det = {np.linalg.det(x):.3g})"
    n = float(np.linalg.norm(x))
    return None if abs(n - 1.0) <= MANIFOLD_TOL else f"{name} is not a unit vector (norm {n:.6g})"


def orthonormality_error(R: np.ndarray) -> float:
    """max |R^T R - I| over a stack of matrices."""
    R = np.asarray(R, dtype=float)
    err = np.swapaxes(R, -1, -2) @ R - np.eye(3)
    return float(np.max(np.abs(err)))


def is_rotation(R: np.ndarray, tol: float = 1e-9) -> bool:
    R = np.asarray(R, dtype=float)
    return bool(orthonormality_error(R) <= tol and np.all(np.linalg.det(R) > 0))


def normalize(v: np.ndarray) -> np.ndarray:
    """Rows of v scaled to unit length."""
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def tangent_part(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Component of w orthogonal to the unit vectors q (row-wise)."""
    return w - np.sum(q * w, axis=-1, keepdims=True) * q


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product; numpy.cross costs ~40 us on tiny arrays, this a few us.
    Component i is a[i+1] b[i+2] - a[i+2] b[i+1] (indices mod 3), as three whole-array operations."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]
