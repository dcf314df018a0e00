"""Elastic plant as Cartesian bodies, integrated by a momentum-conserving splitting.

Each quadrotor is a point mass (with an attitude) tied to its attachment point on the load
by a spring-damper along the cable. The force is central and equal-and-opposite, so a
splitting of the Hamiltonian into kicks (forces) and drifts (free flight of every body)
conserves linear and angular momentum to round-off:

- kick: velocities and body angular momenta change by h * force, positions fixed;
- drift: x += h v, and each rigid body rotates freely. The free rigid body is split once more
  along its principal axes (rotations about a body axis are exact), so R stays on SO(3) and the
  spatial angular momentum R Pi is kept exactly.

One step is  kick_explicit(h/2) . drift(h) . kick_implicit(h/2).  The first kick evaluates the
damper at the old velocities, the last one at the new velocities (a linear n x n solve with the
cables' Delassus matrix). Each kick is the other's adjoint, so the step is symmetric (order 2,
Stoermer-Verlet for c = 0, and the damper alone is integrated by the A-stable trapezoidal rule);
the Yoshida triple jump of it has order 4.

The cable law (tensions, the implicit kick's spring and damper) is cable.py's. This module is the
numpy reference of the compiled kernel components/native/plant.c, which the Plant's C model runs
(tests/components/test_plant_native.py holds the two to rounding). The state is one float64 buffer, `state`, of
which x_L, v_L, x_Q, v_Q, R and Pi are views.
"""
from __future__ import annotations

import math

import numpy as np

from ..manifold import E3, cross
from . import cable
from .cable import tension
from .params import PlantParams, substeps
from .state import BodyState, Inputs

_CBRT2 = 2.0 ** (1.0 / 3.0)
YOSHIDA = (1.0 / (2.0 - _CBRT2), -_CBRT2 / (2.0 - _CBRT2), 1.0 / (2.0 - _CBRT2))
# Largest sub-step, as omega_max * h with omega_max = sqrt(k * lambda_max(W)) the fastest axial
# cable frequency: inside the stability interval (2 for Verlet, ~1.57 for the Yoshida composition)
# with a margin. The Yoshida composition takes one negative sub-step, which turns a stiff damper
# into an amplifier, so order 4 also needs c * lambda_max(W) * h <= 0.5; when that would force a
# smaller step than the spring does, the automatic choice (order 0) is order 2, whose damper is
# integrated by the A-stable trapezoidal rule at any c.
OMEGA_H = {2: 1.0, 4: 0.5}
DAMPER_H = 0.5
# symmetric Strang splitting of the free rigid body over its principal axes
_AXES = ((0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5))


def state_views(state: np.ndarray, n: int) -> dict[str, np.ndarray]:
    """x_L, v_L, x_Q (n, 3), v_Q (n, 3), R (n+1, 3, 3), Pi (n+1, 3) as views of one flat buffer."""
    shapes = {"x_L": (3,), "v_L": (3,), "x_Q": (n, 3), "v_Q": (n, 3), "R": (n + 1, 3, 3), "Pi": (n + 1, 3)}
    views, at = {}, 0
    for name, shape in shapes.items():
        size = int(np.prod(shape))
        views[name] = state[at:at + size].reshape(shape)
        at += size
    return views


def _principal(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    I, V = np.linalg.eigh(J)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    return I, V


class CartesianIntegrator:
    """Owns the state in principal-axis frames; converts to/from BodyState at the boundary.

    x_L, v_L, x_Q, v_Q, R, Pi are views of `state`: write into them, never rebind them. Copies and
    pickles rebuild the views."""

    def __init__(self, p: PlantParams, order: int = 0, max_step: float = 1e-3):
        if order not in (0, 2, 4):
            raise ValueError("integrator.order must be 0 (automatic), 2 or 4")
        self.p, self.max_step = p, max_step
        n = p.n
        I_L, self.V_L = _principal(p.J_L)
        I_Q, self.V_Q = _principal(p.J_Q)
        self.I = np.vstack([I_L, np.tile(I_Q, (n, 1))])     # (n+1, 3) principal inertias
        self.r = p.r @ self.V_L                               # attachment points, load principal frame
        self.e3_Q = self.V_Q.T @ E3                           # thrust axis, quad principal frame
        self.g_vec = -p.g * E3
        lam = p.inverse_mass_bound()
        omega_max, damp_max = math.sqrt(p.k * lam), p.c * lam
        h4 = OMEGA_H[4] / omega_max if damp_max == 0 else min(OMEGA_H[4] / omega_max, DAMPER_H / damp_max)
        if order == 0:
            order = 4 if h4 >= min(max_step, OMEGA_H[4] / omega_max) else 2
        self.order = order
        self.h_stable = h4 if order == 4 else OMEGA_H[2] / omega_max
        self._geom = None  # cached cable geometry of the present positions (see _geometry)
        self.state = np.zeros(18 * (n + 1))
        self._views = state_views(self.state, n)
        self.x_L, self.v_L, self.x_Q, self.v_Q, self.R, self.Pi = self._views.values()

    def __reduce__(self):
        # a plain deep copy would turn the views into arrays of their own, apart from the copied state
        return _rebuilt, (self.p, self.order, self.max_step, self.state)

    # -- state conversion --------------------------------------------------------------
    def load(self, b: BodyState) -> None:
        self._geom = None
        self.x_L[:], self.v_L[:] = b.x_L, b.v_L
        self.x_Q[:], self.v_Q[:] = b.x_Q, b.v_Q
        self.R[0] = b.R_L @ self.V_L
        self.R[1:] = b.R_Q @ self.V_Q
        Om = np.vstack([b.Omega_L @ self.V_L, b.Omega_Q @ self.V_Q])
        self.Pi[:] = self.I * Om

    def bodies(self) -> BodyState:
        Om = self.Pi / self.I
        return BodyState(self.x_L.copy(), self.v_L.copy(), self.R[0] @ self.V_L.T, self.V_L @ Om[0],
                         self.x_Q.copy(), self.v_Q.copy(), self.R[1:] @ self.V_Q.T, Om[1:] @ self.V_Q.T)

    def hidden(self) -> dict:
        return {k: v.tolist() for k, v in self._views.items()}

    def restore(self, h: dict) -> None:
        """Write a hidden() dict back into the state buffer (in place: the views stay valid)."""
        for k, v in h.items():
            self._views[k][...] = np.array(v, dtype=float)
        self._geom = None

    # -- forces ---------------------------------------------------------------------------
    def _geometry(self):
        """(l, q, b) of the cables at the present positions; kept until a drift moves the bodies (a
        kick changes velocities only), so back-to-back kicks and the published accelerations share it."""
        if self._geom is None:
            self._geom = self._compute_geometry()
        return self._geom

    def _compute_geometry(self):
        RL = self.R[0]
        d = self.x_L + self.r @ RL.T - self.x_Q
        l = np.sqrt(np.einsum("ij,ij->i", d, d))
        q = d / l[:, None]
        qb = q @ RL                                           # q in the load principal frame
        b = cross(self.r, qb)                              # row j: generalized direction on Pi_L
        return l, q, b

    def _dl(self, q, b):
        Om_L = self.Pi[0] / self.I[0]
        return q @ self.v_L + b @ Om_L - np.einsum("ij,ij->i", q, self.v_Q)

    def _impulse(self, T, q, b, h):
        """Velocity change of the generalized force -G^T T over time h."""
        self.v_L -= (h / self.p.m_L) * (T @ q)
        self.Pi[0] -= h * (T @ b)
        self.v_Q += (h / self.p.m_Q) * (T[:, None] * q)

    def _external(self, u: Inputs, h):
        p = self.p
        self.v_L += h * (self.g_vec + u.F_d / p.m_L)
        self.Pi[0] += h * (u.M_d @ self.V_L)
        thrust = self.R[1:] @ self.e3_Q
        self.v_Q += h * (self.g_vec + (u.f / p.m_Q)[:, None] * thrust)
        self.Pi[1:] += h * (u.M @ self.V_Q)

    def _kick_explicit(self, u: Inputs, h):
        l, q, b = self._geometry()
        T = tension(self.p, l, self._dl(q, b))
        self._external(u, h)
        self._impulse(T, q, b, h)

    def _kick_implicit(self, u: Inputs, h):
        """Kick with the damper at the *new* velocities (cable.kick_implicit)."""
        p = self.p
        l, q, b = self._geometry()
        saved = (self.v_L.copy(), self.Pi.copy(), self.v_Q.copy())

        def restart():
            self.v_L[:], self.Pi[:], self.v_Q[:] = saved
            self._external(u, h)

        def delassus():
            return (q @ q.T) / p.m_L + (b / self.I[0]) @ b.T + np.eye(len(l)) / p.m_Q

        cable.kick_implicit(p, l - p.L, h, delassus, restart, lambda T: self._impulse(T, q, b, h),
                            lambda: self._dl(q, b))

    def _drift(self, h):
        self._geom = None
        self.x_L += h * self.v_L
        self.x_Q += h * self.v_Q
        R, Pi, I = self.R, self.Pi, self.I
        for axis, frac in _AXES:
            # exact flow of Pi_a^2 / (2 I_a): rotation about body axis a by h Pi_a / I_a,
            # written on the two affected columns of R and components of Pi
            i, j = (axis + 1) % 3, (axis + 2) % 3
            th = (frac * h) * Pi[:, axis] / I[:, axis]
            c, s = np.cos(th), np.sin(th)
            Ri, Rj = R[:, :, i].copy(), R[:, :, j]
            R[:, :, i] = c[:, None] * Ri + s[:, None] * Rj
            R[:, :, j] = c[:, None] * Rj - s[:, None] * Ri
            Pii = Pi[:, i].copy()
            Pi[:, i] = c * Pii + s * Pi[:, j]
            Pi[:, j] = c * Pi[:, j] - s * Pii

    def _verlet(self, u: Inputs, h):
        self._kick_explicit(u, 0.5 * h)
        self._drift(h)
        self._kick_implicit(u, 0.5 * h)

    # -- public ---------------------------------------------------------------------------
    def substeps(self, h: float) -> int:
        stable = self.h_stable < self.max_step
        return substeps(h, min(self.max_step, self.h_stable), "cable.k" if stable else "integrator.max_step")

    def step(self, u: Inputs, h: float) -> None:
        """Advance by h with inputs held constant (zero-order hold)."""
        m = self.substeps(h)
        hs = h / m
        weights = YOSHIDA if self.order == 4 else (1.0,)
        for _ in range(m):
            for w in weights:
                self._verlet(u, w * hs)

    def accelerations(self, u: Inputs):
        """Load acceleration (inertial) and angular acceleration (body) at the current state."""
        p = self.p
        l, q, b = self._geometry()
        T = tension(p, l, self._dl(q, b))
        a = self.g_vec + (u.F_d - T @ q) / p.m_L
        Om = self.Pi[0] / self.I[0]
        tau = u.M_d @ self.V_L - T @ b - cross(Om, self.Pi[0])
        return a, self.V_L @ (tau / self.I[0]), T


def _rebuilt(p, order, max_step, state) -> CartesianIntegrator:
    """A CartesianIntegrator with the given state (pickles and copies; the geometry is recomputed)."""
    it = CartesianIntegrator(p, order, max_step)
    it.state[:] = state
    return it
