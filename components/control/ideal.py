"""The load controller in closed loop with the reduced (inelastic) model and ideal thrust.

Ideal thrust: quadrotor j produces exactly the force u_j (its attitude is not simulated), which
is the system the paper's theorem (Prop: gains) is about. Used by the tests and for gain studies; the full
stack (attitude loops, elastic cables) is the orchestrator's business.
"""
from __future__ import annotations

import numpy as np

from ..manifold import E3, cross, hat, normalize, project_so3
from ..plant.coordinates import reduced_accelerations
from ..plant.state import CoordState, Inputs
from .attitude import desired_attitude
from .load import LoadLaw, LoadState, reference_series
from .reference import Trajectory

FIELDS = ("x", "v", "R", "Omega", "q", "omega")


def thrust_attitudes(u: np.ndarray) -> np.ndarray:
    """Attitudes with R_j e3 = u_j / |u_j| (any heading)."""
    e1, e2 = np.eye(3)[0], np.eye(3)[1]
    return np.array([desired_attitude(normalize(x) if np.any(x) else E3, e1, e2) for x in u])


def plant_accelerations(law: LoadLaw, s: LoadState, u: np.ndarray, F_d=None, M_d=None):
    """(dv_L, dOmega_L, domega_j, T_j) of the reduced model with quadrotor forces u_j."""
    p = law.p
    cs = CoordState(s.x, s.v, s.R, s.Omega, s.q, s.omega, np.full(p.n, p.L), np.zeros(p.n),
                    thrust_attitudes(u), np.zeros((p.n, 3)))
    zero = np.zeros(3)
    inp = Inputs(np.linalg.norm(u, axis=1), np.zeros((p.n, 3)), zero if F_d is None else F_d,
                 zero if M_d is None else M_d)
    return reduced_accelerations(p, cs, inp)


class IdealLoop:
    """RK4 of the closed loop. hold=False re-evaluates u at every stage (the continuous-time
    closed loop); hold=True keeps u from the step's start (a sampled controller, as in co-simulation)."""

    def __init__(self, law: LoadLaw, traj: Trajectory, hold: bool = False, disturbance=None):
        self.law, self.traj, self.hold, self.disturbance = law, traj, hold, disturbance

    def control(self, s: LoadState, t: float) -> dict:
        return self.law(s, reference_series(self.traj.evaluate(t)))

    def rates(self, s: LoadState, t: float, u: np.ndarray | None = None) -> LoadState:
        if u is None:
            u = self.control(s, t)["u"]
        F_d, M_d = self.disturbance(t) if self.disturbance else (None, None)
        dv, dOm, dw, _ = plant_accelerations(self.law, s, u, F_d, M_d)
        return LoadState(s.v, dv, s.R @ hat(s.Omega), dOm, cross(s.omega, s.q), dw)

    def step(self, s: LoadState, t: float, h: float) -> LoadState:
        u = self.control(s, t)["u"] if self.hold else None
        ks, y = [], s
        for c, dt in ((0.0, 0.0), (0.5, 0.5), (0.5, 0.5), (1.0, 1.0)):
            if ks:
                y = _axpy(s, c * h, ks[-1])
            ks.append(self.rates(y, t + dt * h, u))
        new = _axpy(s, h / 6.0, _sum(ks[0], _sum(_scale(ks[1], 2.0), _sum(_scale(ks[2], 2.0), ks[3]))))
        new.R = project_so3(new.R)
        new.q = normalize(new.q)
        new.omega = new.omega - np.sum(new.omega * new.q, axis=1)[:, None] * new.q
        return new


def _axpy(s: LoadState, a: float, d: LoadState) -> LoadState:
    return LoadState(*(getattr(s, f) + a * getattr(d, f) for f in FIELDS))


def _sum(a: LoadState, b: LoadState) -> LoadState:
    return _axpy(a, 1.0, b)


def _scale(a: LoadState, k: float) -> LoadState:
    return LoadState(*(k * getattr(a, f) for f in FIELDS))
