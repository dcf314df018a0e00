"""Plant state in the paper's coordinates and in Cartesian bodies, and the maps between them."""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..errors import ParameterError
from ..manifold import cross, orthonormality_error, tangent_part
from .params import PlantParams

ORTHO_TOL = 1e-9
UNIT_TOL = 1e-9


@dataclass
class Inputs:
    """Thrust f_j along R_j e3, body moments M_j, disturbance force (inertial) and moment (load body)."""
    f: np.ndarray      # (n,)
    M: np.ndarray      # (n, 3)
    F_d: np.ndarray    # (3,)
    M_d: np.ndarray    # (3,)

    @classmethod
    def zero(cls, n: int) -> "Inputs":
        return cls(np.zeros(n), np.zeros((n, 3)), np.zeros(3), np.zeros(3))


@dataclass
class CoordState:
    """The paper's coordinates: load pose and twist, cable directions/lengths, quadrotor attitudes."""
    x_L: np.ndarray
    v_L: np.ndarray
    R_L: np.ndarray
    Omega_L: np.ndarray
    q: np.ndarray        # (n, 3) unit, from quadrotor j to its attachment point
    omega: np.ndarray    # (n, 3) orthogonal to q
    l: np.ndarray        # (n,)
    dl: np.ndarray       # (n,)
    R_Q: np.ndarray      # (n, 3, 3)
    Omega_Q: np.ndarray  # (n, 3)

    def copy(self) -> "CoordState":
        return CoordState(*(np.array(getattr(self, f.name), dtype=float) for f in fields(self)))

    def validate(self, n: int) -> None:
        """Reject states that are not on the manifold, naming the initial-state parameter."""
        for f in fields(self):
            a = np.asarray(getattr(self, f.name), dtype=float)
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"init.{f.name}", "must be finite (got NaN or Inf)")
        if orthonormality_error(self.R_L) > ORTHO_TOL or np.linalg.det(self.R_L) <= 0:
            raise ParameterError("init.load.R", f"must be a rotation matrix (R^T R = I to {ORTHO_TOL}, det = +1)")
        for j in range(n):
            if orthonormality_error(self.R_Q[j]) > ORTHO_TOL or np.linalg.det(self.R_Q[j]) <= 0:
                raise ParameterError(f"init.quad[{j + 1}].R", f"must be a rotation matrix (R^T R = I to {ORTHO_TOL}, det = +1)")
            nq = float(np.linalg.norm(self.q[j]))
            if abs(nq - 1.0) > UNIT_TOL:
                raise ParameterError(f"init.cable[{j + 1}].q", f"must be a unit vector (|q| = 1 to {UNIT_TOL}), |q| = {nq!r}")
            if self.l[j] <= 0:
                raise ParameterError(f"init.cable[{j + 1}].l", f"must be > 0, got {self.l[j]}")


@dataclass
class BodyState:
    """Cartesian bodies: the load, and each quadrotor as a point mass with an attitude."""
    x_L: np.ndarray
    v_L: np.ndarray
    R_L: np.ndarray
    Omega_L: np.ndarray
    x_Q: np.ndarray      # (n, 3)
    v_Q: np.ndarray      # (n, 3)
    R_Q: np.ndarray      # (n, 3, 3)
    Omega_Q: np.ndarray  # (n, 3)

    def copy(self) -> "BodyState":
        return BodyState(*(np.array(getattr(self, f.name), dtype=float) for f in fields(self)))


def attachment_points(p: PlantParams, x_L, v_L, R_L, Omega_L):
    """Positions and velocities of the attachment points x_L + R_L r_j."""
    pos = x_L + p.r @ R_L.T
    vel = v_L + cross(Omega_L, p.r) @ R_L.T
    return pos, vel


def to_bodies(p: PlantParams, s: CoordState) -> BodyState:
    """x_Qj = x_L + R_L r_j - l_j q_j and its time derivative."""
    pos, vel = attachment_points(p, s.x_L, s.v_L, s.R_L, s.Omega_L)
    omega = tangent_part(s.q, s.omega)
    dq = cross(omega, s.q)
    x_Q = pos - s.l[:, None] * s.q
    v_Q = vel - s.dl[:, None] * s.q - s.l[:, None] * dq
    return BodyState(s.x_L.copy(), s.v_L.copy(), s.R_L.copy(), s.Omega_L.copy(), x_Q, v_Q, s.R_Q.copy(), s.Omega_Q.copy())


def cable_kinematics(p: PlantParams, b: BodyState):
    """(q, omega, l, dl) of every cable from the bodies."""
    pos, vel = attachment_points(p, b.x_L, b.v_L, b.R_L, b.Omega_L)
    d = pos - b.x_Q
    dd = vel - b.v_Q
    l = np.linalg.norm(d, axis=1)
    q = d / l[:, None]
    dl = np.sum(q * dd, axis=1)
    omega = cross(q, dd) / l[:, None]
    return q, omega, l, dl


def to_coords(p: PlantParams, b: BodyState) -> CoordState:
    q, omega, l, dl = cable_kinematics(p, b)
    return CoordState(b.x_L.copy(), b.v_L.copy(), b.R_L.copy(), b.Omega_L.copy(), q, omega, l, dl,
                      b.R_Q.copy(), b.Omega_Q.copy())
