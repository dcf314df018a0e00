"""The paper's coordinates: Proposition 1 (corrected) solved as a linear system, and the reduced model.

Proposition 1, corrected (see docs/model.md): with zeta_j = l_j q_j,
  m_eff (dv_L + g e3) = sum_j [u_j + m_Q zeta_j'' - m_Q R_L (hat(Omega)^2 + hat(dOmega)) r_j] + F_d
  J_eff dOmega + Omega x J_eff Omega = sum_j m_Q hat(r_j) R_L^T (-g e3 - dv_L + zeta_j'' + u_j/m_Q) + M_d
  q_j . [zeta_j'' - dv_L - R_L(hat(Omega)^2 + hat(dOmega)) r_j - g e3 + u_j/m_Q] = -T_j / m_Q      (ldyn)
  q_j x [zeta_j'' - dv_L - R_L(hat(Omega)^2 + hat(dOmega)) r_j - g e3 + u_j/m_Q] = 0              (qjdyn)
with m_eff = m_L + n m_Q, J_eff = J_L - m_Q sum hat(r_j)^2, u_j = f_j R_j e3, T_j = k(l_j - L) + c dl_j.
(ldyn) and (qjdyn) are the parts of one vector equation along and across q_j, so each cable
contributes three rows. The reduced (inelastic) model is the same Lagrangian restricted to l_j = L:
(ldyn) then only yields the constraint force T_j, and zeta_j'' = L q_j'' with q_j'' = dw_j x q_j - |w_j|^2 q_j.
"""
from __future__ import annotations

import numpy as np

from ..manifold import E3, cross, hat, normalize, project_so3, tangent_part
from .cable import tension
from .params import PlantParams, substeps
from .state import CoordState, Inputs


def _common(p: PlantParams, s: CoordState, u: Inputs):
    RL = s.R_L
    Hr = hat(p.r)                                      # (n,3,3)
    RHr = RL @ Hr                                      # R_L hat(r_j)
    HrRt = Hr @ RL.T                                   # hat(r_j) R_L^T
    Om2r = cross(s.Omega_L, cross(s.Omega_L, p.r)) @ RL.T   # R_L hat(Omega)^2 r_j
    uj = u.f[:, None] * s.R_Q[:, :, 2]
    s0 = Om2r + p.g * E3 - uj / p.m_Q                  # per-cable right-hand side without tension
    Jeff = p.J_eff
    rhs_x = uj.sum(0) - p.m_Q * Om2r.sum(0) - p.m_eff * p.g * E3 + u.F_d
    rhs_R = (-cross(s.Omega_L, Jeff @ s.Omega_L)
             + np.einsum("jab,jb->a", HrRt, uj - p.m_Q * p.g * E3) + u.M_d)
    return RHr, HrRt, s0, Jeff, rhs_x, rhs_R


def _quad_attitude_rates(p: PlantParams, s: CoordState, u: Inputs) -> np.ndarray:
    JO = s.Omega_Q @ p.J_Q.T
    return np.linalg.solve(p.J_Q, (cross(JO, s.Omega_Q) + u.M).T).T


def prop1_accelerations(p: PlantParams, s: CoordState, u: Inputs):
    """Solve Proposition 1 for (dv_L, dOmega_L, zeta''_j) as one (6 + 3n) linear system."""
    n = p.n
    RHr, HrRt, s0, Jeff, rhs_x, rhs_R = _common(p, s, u)
    N = 6 + 3 * n
    A = np.zeros((N, N))
    b = np.zeros(N)
    A[0:3, 0:3] = p.m_eff * np.eye(3)
    A[0:3, 3:6] = -p.m_Q * RHr.sum(0)
    A[3:6, 0:3] = p.m_Q * HrRt.sum(0)
    A[3:6, 3:6] = Jeff
    b[0:3], b[3:6] = rhs_x, rhs_R
    T = tension(p, s.l, s.dl)
    for j in range(n):
        c = slice(6 + 3 * j, 9 + 3 * j)
        A[0:3, c] = -p.m_Q * np.eye(3)
        A[3:6, c] = -p.m_Q * HrRt[j]
        A[c, 0:3] = -np.eye(3)
        A[c, 3:6] = RHr[j]
        A[c, c] = np.eye(3)
        b[c] = s0[j] - s.q[j] * (T[j] / p.m_Q)
    X = np.linalg.solve(A, b)
    return X[0:3], X[3:6], X[6:].reshape(n, 3), T


def reduced_accelerations(p: PlantParams, s: CoordState, u: Inputs):
    """Inelastic cables (l_j = L): solve for (dv_L, dOmega_L, domega_j); return the constraint tensions."""
    n, L = p.n, p.L
    RHr, HrRt, s0, Jeff, rhs_x, rhs_R = _common(p, s, u)
    N = 6 + 3 * n
    A = np.zeros((N, N))
    b = np.zeros(N)
    w2q = np.sum(s.omega**2, axis=1)[:, None] * s.q              # |w_j|^2 q_j
    Hq = hat(s.q)
    A[0:3, 0:3] = p.m_eff * np.eye(3)
    A[0:3, 3:6] = -p.m_Q * RHr.sum(0)
    A[3:6, 0:3] = p.m_Q * HrRt.sum(0)
    A[3:6, 3:6] = Jeff
    b[0:3] = rhs_x - p.m_Q * L * w2q.sum(0)
    b[3:6] = rhs_R - p.m_Q * L * np.einsum("jab,jb->a", HrRt, w2q)
    for j in range(n):
        c = slice(6 + 3 * j, 9 + 3 * j)
        P = np.eye(3) - np.outer(s.q[j], s.q[j])
        A[0:3, c] = p.m_Q * L * Hq[j]                             # -m_Q zeta'' with zeta'' = -L hat(q) dw - L|w|^2 q
        A[3:6, c] = p.m_Q * L * HrRt[j] @ Hq[j]
        A[c, 0:3] = -P
        A[c, 3:6] = P @ RHr[j]
        A[c, c] = -L * Hq[j] + np.outer(s.q[j], s.q[j])           # across q: the dynamics; along q: q . dw = 0
        b[c] = P @ s0[j]
    X = np.linalg.solve(A, b)
    dv, dOm, dw = X[0:3], X[3:6], X[6:].reshape(n, 3)
    along = dv[None, :] - RHr @ dOm + s0                         # q-part of the cable equation, T = m_Q q.(...) + m_Q L |w|^2
    T = p.m_Q * (np.sum(s.q * along, axis=1) + L * np.sum(s.omega**2, axis=1))
    return dv, dOm, dw, T


def _derivative(p: PlantParams, s: CoordState, u: Inputs, reduced: bool):
    """Time derivative of every field of CoordState (R' as a matrix), plus tensions."""
    if reduced:
        dv, dOm, dw, T = reduced_accelerations(p, s, u)
        ddl = np.zeros(p.n)
    else:
        dv, dOm, zdd, T = prop1_accelerations(p, s, u)
        l = s.l[:, None]
        ddl = np.sum(s.q * zdd, axis=1) + s.l * np.sum(s.omega**2, axis=1)
        dw = (cross(s.q, zdd) - 2.0 * s.dl[:, None] * s.omega) / l
    dR_L = s.R_L @ hat(s.Omega_L)
    dR_Q = s.R_Q @ hat(s.Omega_Q)
    d = CoordState(s.v_L, dv, dR_L, dOm, cross(s.omega, s.q), dw, s.dl.copy(), ddl, dR_Q,
                   _quad_attitude_rates(p, s, u))
    return d, T


_FIELDS = ("x_L", "v_L", "R_L", "Omega_L", "q", "omega", "l", "dl", "R_Q", "Omega_Q")


def _axpy(s: CoordState, h: float, d: CoordState) -> CoordState:
    return CoordState(*(getattr(s, f) + h * getattr(d, f) for f in _FIELDS))


def _retract(s: CoordState) -> CoordState:
    """Back onto the manifold after an RK4 step taken in the embedding space."""
    s.R_L = project_so3(s.R_L)
    s.R_Q = project_so3(s.R_Q)
    s.q = normalize(s.q)
    s.omega = tangent_part(s.q, s.omega)
    return s


class CoordinateIntegrator:
    """Classical RK4 in the paper's coordinates, projected back onto SO(3) and S^2 after each step."""

    def __init__(self, p: PlantParams, reduced: bool, max_step: float = 1e-3):
        self.p, self.reduced, self.max_step = p, reduced, max_step

    def load(self, s: CoordState) -> None:
        self.s = s.copy()
        if self.reduced:
            self.s.l[:] = self.p.L
            self.s.dl[:] = 0.0
        self.s.omega = tangent_part(self.s.q, self.s.omega)

    def state(self) -> CoordState:
        return self.s.copy()

    def hidden(self) -> dict:
        return {f: getattr(self.s, f).tolist() for f in _FIELDS}

    def restore(self, h: dict) -> None:
        self.s = CoordState(*(np.array(h[f], dtype=float) for f in _FIELDS))

    def substeps(self, h: float) -> int:
        return substeps(h, self.max_step, "integrator.max_step")

    def step(self, u: Inputs, h: float) -> None:
        m = self.substeps(h)
        hs = h / m
        for _ in range(m):
            s = self.s
            k1, _ = _derivative(self.p, s, u, self.reduced)
            k2, _ = _derivative(self.p, _axpy(s, hs / 2, k1), u, self.reduced)
            k3, _ = _derivative(self.p, _axpy(s, hs / 2, k2), u, self.reduced)
            k4, _ = _derivative(self.p, _axpy(s, hs, k3), u, self.reduced)
            new = CoordState(*(getattr(s, f) + hs / 6 * (getattr(k1, f) + 2 * getattr(k2, f) + 2 * getattr(k3, f)
                                                         + getattr(k4, f)) for f in _FIELDS))
            self.s = _retract(new)

    def accelerations(self, u: Inputs):
        d, T = _derivative(self.p, self.s, u, self.reduced)
        return d.v_L, d.Omega_L, T
