"""The load position/attitude controller of the paper's control-design section (sec5): thrust vectors u_j for the reduced model.

Per cable j (q_j from quadrotor j to its attachment point, mu_j the force of cable j on the load):
  F~ = m_L (-k_x e_x - k_v e_v + dv_d + g e3)                                        (cont2)
  M~ = -k_R e_R - k_Omega e_Omega + hat(R^T R_d Omega_d) J_L R^T R_d Omega_d + J_L R^T R_d dOmega_d   (cont3)
  mu~ = diag(R_L) P^T (P P^T)^-1 [R_L^T F~; M~]   (minimum norm),  mu_j = q_j q_j^T mu~_j   (cont1)
  q_d = -mu~_j / |mu~_j|,  w_d = q_d x dq_d,  dw_d = q_d x ddq_d
  u_par  = mu_j + m_Q L |w_j|^2 q_j + m_Q q_j q_j^T a_j                                (controllers)
  u_perp = m_Q L hat(q_j)(-k_q e_q - k_omega e_omega - (q_j . w_d) dq_j - hat(q_j)^2 dw_d) - m_Q hat(q_j)^2 a_j
  a_j = dv_L + g e3 + R_L hat(Omega)^2 r_j - R_L hat(r_j) dOmega_L
Two choices the paper leaves open (docs/control.md):
- dv_L, dOmega_L in a_j are by default the closed-loop model's, m_L (dv_L + g e3) = sum mu_j and
  J_L dOmega + Omega x J_L Omega = sum hat(r_j) R_L^T mu_j. They depend on the state only, so u is an
  explicit function of the state, and on the reduced model they are the true accelerations: the
  algebraic loop u -> accelerations -> a_j -> u is solved exactly. `accel_source` = "measured" uses
  the plant's load.a / load.dOmega instead (one step old).
- dq_d and ddq_d are exact time derivatives along that closed-loop flow: the load state is
  expanded as a Taylor series by integrating its vector field term by term (Taylor.py), and mu~ is
  evaluated on the series. No filter, no memory.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..manifold import E3, cross
from ..plant.params import PlantParams, allocation_matrix
from .taylor import Taylor, concat, dot, hat, lift, norm, rotation_series, vee
from .taylor import cross as tcross

GAIN_NAMES = ("k_x", "k_v", "k_R", "k_Omega", "k_q", "k_omega")
ACCEL_SOURCES = ("model", "measured")
MU_MIN = 1e-9     # N: below this a cable is asked for no force and has no desired direction


@dataclass(frozen=True)
class LoadGains:
    k_x: float = 600.0       # 1/s^2, the paper's
    k_v: float = 600.0       # 1/s, the paper's
    k_R: float = 600.0       # N m / rad
    k_Omega: float = 600.0   # N m s / rad
    k_q: float = 2500.0      # 1/s^2: cable loop omega_q = 50 rad/s, critically damped
    k_omega: float = 100.0   # 1/s

    def __post_init__(self):
        for name in GAIN_NAMES:
            x = float(getattr(self, name))
            if not (np.isfinite(x) and x > 0):
                raise ParameterError(name, f"gains must be finite and > 0, got {x}")


@dataclass
class LoadState:
    x: np.ndarray
    v: np.ndarray
    R: np.ndarray
    Omega: np.ndarray
    q: np.ndarray            # (n, 3)
    omega: np.ndarray        # (n, 3)
    a: np.ndarray | None = None        # measured load acceleration (accel_source = "measured")
    dOmega: np.ndarray | None = None


class LoadLaw:
    def __init__(self, p: PlantParams, gains: LoadGains, accel_source: str = "model"):
        if accel_source not in ACCEL_SOURCES:
            raise ParameterError("accel_source", f"unknown {accel_source!r}; allowed: {', '.join(ACCEL_SOURCES)}")
        self.p, self.k, self.accel_source = p, gains, accel_source
        P = allocation_matrix(p.r)                       # PlantParams has checked rank(P) = 6
        self.P_pinv = P.T @ np.linalg.inv(P @ P.T)
        self.J_inv = np.linalg.inv(p.J_L)

    # -- the allocation: the part of the law that is differentiated ---------------------------
    def allocate(self, x: Taylor, v: Taylor, R: Taylor, Om: Taylor, ref: dict) -> dict:
        """F~, M~, errors and mu~ (n, 3) on series of the load state and reference."""
        p, k = self.p, self.k
        e_x, e_v = x - ref["x"], v - ref["v"]
        F = (e_x * -k.k_x - e_v * k.k_v + ref["a"] + p.g * E3) * p.m_L
        Rt = R.T
        E = ref["R"].T @ R
        e_R = vee(E - E.T) * 0.5
        RtRd = Rt @ ref["R"]
        Om_d = RtRd @ ref["Omega"]                       # desired rate in the load frame
        e_Om = Om - Om_d
        M = (e_R * -k.k_R - e_Om * k.k_Omega + tcross(Om_d, Om_d @ p.J_L.T)
             + (RtRd @ ref["dOmega"]) @ p.J_L.T)
        nu = (self.P_pinv @ concat([Rt @ F, M])).reshape(p.n, 3)
        return dict(F=F, M=M, e_x=e_x, e_v=e_v, e_R=e_R, e_Omega=e_Om, mu_d=nu @ Rt)

    def accelerations(self, mu_d: Taylor, q: Taylor, R: Taylor, Om: Taylor) -> tuple[Taylor, Taylor]:
        """Closed-loop load accelerations when cable j pulls with mu_j = q_j q_j^T mu~_j."""
        p = self.p
        mu = q * dot(q, mu_d).column()
        a = mu.sum(0) / p.m_L - p.g * E3
        torque = tcross(lift(p.r, mu.order), mu @ R).sum(0)
        dOm = (torque - tcross(Om, Om @ p.J_L.T)) @ self.J_inv.T
        return a, dOm

    def flow(self, s: LoadState, ref: dict, order: int = 2) -> dict:
        """Taylor-mode integration of the closed loop: the load state and mu~ to `order`."""
        z = [Taylor([s.x]), Taylor([s.v]), Taylor([s.R]), Taylor([s.Omega])]
        q = Taylor([s.q, cross(s.omega, s.q)])
        for k in range(order):
            x, v, R, Om = z
            out = self.allocate(x, v, R, Om, ref)
            a, dOm = self.accelerations(out["mu_d"], q.truncate(k), R, Om)
            rates = (v, a, R @ hat(Om), dOm)
            z = [zi.extend(ri.c[k] / (k + 1)) for zi, ri in zip(z, rates)]
        out = self.allocate(*z, ref)
        out["z"] = z
        return out

    # -- the thrusts ----------------------------------------------------------------------------
    def __call__(self, s: LoadState, ref: dict) -> dict:
        p, k = self.p, self.k
        out = self.flow(s, ref)
        mu_d = out["mu_d"]
        q_d = desired_directions(mu_d, s.q)
        qd, dqd, ddqd = q_d.derivs()
        w_d, dw_d = cross(qd, dqd), cross(qd, ddqd)
        q, w = s.q, s.omega
        mu = q * np.sum(q * mu_d.value, axis=1)[:, None]
        if self.accel_source == "measured":
            dv, dOm = s.a, s.dOmega
        else:                                            # the flow's first-order terms
            dv, dOm = out["z"][1].c[1], out["z"][3].c[1]
        # a_j = dv + g e3 + R hat(Om)^2 r_j - R hat(r_j) dOm, rows j
        a_j = dv + p.g * E3 + (cross(s.Omega, cross(s.Omega, p.r)) + cross(dOm, p.r)) @ s.R.T
        qa = np.sum(q * a_j, axis=1)[:, None]
        w2 = np.sum(w * w, axis=1)[:, None]
        u_par = mu + p.m_Q * p.L * w2 * q + p.m_Q * qa * q
        e_q = cross(qd, q)
        e_w = w + cross(q, cross(q, w_d))
        dq = cross(w, q)
        inner = (-k.k_q * e_q - k.k_omega * e_w - np.sum(q * w_d, axis=1)[:, None] * dq
                 - cross(q, cross(q, dw_d)))
        u_perp = p.m_Q * p.L * cross(q, inner) - p.m_Q * cross(q, cross(q, a_j))
        vals = {name: out[name].value for name in ("F", "M", "e_x", "e_v", "e_R", "e_Omega")}
        return dict(vals, u=u_par + u_perp, mu_d=mu_d.value, mu=mu, q_d=qd, w_d=w_d, dw_d=dw_d,
                    e_q=e_q, e_omega=e_w, a=dv, dOmega=dOm)


def reference_series(d: dict, order: int = 2) -> dict:
    """The law's reference input: series of x_d, v_d, dv_d, R_d, Omega_d, dOmega_d from the
    Reference's outputs {'x', 'v', 'a', 'j', 's', 'R', 'Omega', 'dOmega', 'ddOmega', 'dddOmega'}."""
    X = Taylor.from_derivs([d[k] for k in ("x", "v", "a", "j", "s")])
    Om = Taylor.from_derivs([d[k] for k in ("Omega", "dOmega", "ddOmega", "dddOmega")])
    V = X.d()
    return dict(x=X.truncate(order), v=V.truncate(order), a=V.d().truncate(order), Omega=Om.truncate(order),
                dOmega=Om.d().truncate(order), R=rotation_series(np.asarray(d["R"], dtype=float), Om, order))


def desired_directions(mu_d: Taylor, q: np.ndarray) -> Taylor:
    """q_d = -mu~ / |mu~| row-wise; a cable asked for no force keeps its direction (q_d = q, at rest)."""
    idle = np.linalg.norm(mu_d.value, axis=1) < MU_MIN
    if idle.any():
        mu_d = Taylor([np.where(idle[:, None], -q if k == 0 else 0.0, c) for k, c in enumerate(mu_d.c)])
    return -mu_d / norm(mu_d).column()
