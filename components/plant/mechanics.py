"""Energy, momentum and power of the Cartesian bodies (shared by every formulation); the cable law is cable.py's."""
from __future__ import annotations

import numpy as np

from ..manifold import E3
from .cable import elastic_energy, spring, taut, tension  # noqa: F401  (tension: the cable law beside the energies)
from .params import PlantParams
from .state import BodyState, cable_kinematics


def kinetic_energy(p: PlantParams, b: BodyState) -> float:
    return float(0.5 * p.m_L * b.v_L @ b.v_L + 0.5 * b.Omega_L @ p.J_L @ b.Omega_L
                 + 0.5 * p.m_Q * np.sum(b.v_Q * b.v_Q)
                 + 0.5 * np.einsum("ja,ab,jb->", b.Omega_Q, p.J_Q, b.Omega_Q))


def potential_energy(p: PlantParams, b: BodyState) -> float:
    """Gravity (zero at z = 0), counting m_L g z_L once, plus the cables' elastic energy."""
    _, _, l, _ = cable_kinematics(p, b)
    return float(p.g * (p.m_L * b.x_L[2] + p.m_Q * np.sum(b.x_Q[:, 2]))) + elastic_energy(p, l)


def linear_momentum(p: PlantParams, b: BodyState) -> np.ndarray:
    return p.m_L * b.v_L + p.m_Q * np.sum(b.v_Q, axis=0)


def angular_momentum(p: PlantParams, b: BodyState) -> np.ndarray:
    """About the inertial origin."""
    H = p.m_L * np.cross(b.x_L, b.v_L) + b.R_L @ (p.J_L @ b.Omega_L)
    H = H + p.m_Q * np.sum(np.cross(b.x_Q, b.v_Q), axis=0)
    return H + np.einsum("jab,bc,jc->a", b.R_Q, p.J_Q, b.Omega_Q)


def input_power(p: PlantParams, b: BodyState, f, M, F_d, M_d) -> float:
    """Power of thrusts, moments and disturbances on the bodies."""
    thrust = f[:, None] * b.R_Q[:, :, 2]
    return float(np.sum(thrust * b.v_Q) + np.sum(M * b.Omega_Q) + F_d @ b.v_L + M_d @ b.Omega_L)


def damping_power(p: PlantParams, b: BodyState) -> float:
    """Power dissipated in the cable dampers (>= 0)."""
    _, _, l, dl = cable_kinematics(p, b)
    stretch = l - p.L
    return float(np.sum((tension(p, l, dl) - spring(p, stretch, taut(p, stretch))) * dl))


def gravity(p: PlantParams) -> np.ndarray:
    return -p.g * E3
