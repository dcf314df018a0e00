"""Quadrotor attitude controller of Lee et al. 2010 (eqn:Mi), one instance per quadrotor.

  b3_d = u / |u|,  b2_d = b3_d x b1 / |b3_d x b1|,  R_d = [b2_d x b3_d, b2_d, b3_d],  f = u . R e3
  M = -(k_R / eps^2) e_R - (k_Omega / eps) e_Omega + Omega x J_Q Omega
      - J_Q (hat(Omega) R^T R_d Omega_d - R^T R_d dOmega_d)
R_d depends on u, whose derivatives the load controller does not provide, so Omega_d and
dOmega_d are backward differences of R_d at the controller's own rate, each smoothed by a
first-order filter (time constant tau_d; 0: raw differences). The memory (last R_d, filter states,
last thrust direction) is hidden state, returned by get_state.
An attitude input quad.R that is not a rotation is an error from the second step on; at
initialisation and in the first step it is taken for a connector not set yet (FMPy's SSP runner
starts every connector at 0.0): the outputs are then the law's for the quadrotor at its desired
attitude and not turning (f = u . b3_d, no moment but the desired rates' feedforward), with one
warning (Block.not_yet_valid). NaN or Inf is always an error.

This block is the numpy implementation, the reference. Its C twin is the AttitudeController model
(components/native/models/attitude_controller.c around attitude_law.c: the law, the differentiator,
the finiteness and rotation checks), which the backends run unless `kernel` = "numpy"; the two
agree to rounding (tests/fmus/test_native_attitude_controller.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..block import Block
from ..errors import NumericalError, ParameterError
from ..interface import Interface, Variable, mat, variables, vec
from ..kernel import kernel_variable
from ..manifold import E3, cross, hat, manifold_problem, normalize, vee
from ..plant.interface import plant_interface
from ..plant.params import PlantParams

PARALLEL_TOL = 1e-6    # |b3 x b1| below this: the heading gives no b2 (see desired_attitude)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector of R (|angle| < pi), accurate for small angles."""
    c = 0.5 * (np.trace(R) - 1.0)
    th = math.acos(min(1.0, max(-1.0, c)))
    s = vee(R)                                  # sin(th) * axis
    k = 1.0 + th * th / 6.0 if th < 1e-4 else th / math.sin(th)
    return k * s


def desired_attitude(b3: np.ndarray, b1: np.ndarray, fallback_b1: np.ndarray) -> np.ndarray:
    """[b2 x b3, b2, b3] with b2 = b3 x b1 normalized. A heading along b3 gives no b2: then
    fallback_b1 is used, and if that is along b3 too, the coordinate axis least aligned with b3."""
    for heading in (b1, fallback_b1, np.eye(3)[np.argmin(np.abs(b3))]):
        b2 = cross(b3, heading)
        if np.linalg.norm(b2) >= PARALLEL_TOL:
            break
    b2 = normalize(b2)
    return np.column_stack([cross(b2, b3), b2, b3])


@dataclass(frozen=True)
class AttitudeParams:
    J_Q: np.ndarray
    k_R: float = 0.6           # N m / rad: with J_Q = diag(0.006, 0.006, 0.012), roll/pitch omega_n = 10/eps rad/s
    k_Omega: float = 0.12      # N m s / rad: roll/pitch critically damped (zeta = 1), yaw zeta = 0.71
    eps: float = 0.04          # roll/pitch 250 rad/s: faster than the cable loop (see docs/control.md)
    tau_d: float = 0.0         # s, filter on the differentiated Omega_d, dOmega_d (0: none)
    b1: tuple = (1.0, 0.0, 0.0)
    f_min: float = 0.0         # N: propellers only push
    f_max: float = 0.0         # N, 0: no upper limit
    M_max: float = 0.0         # N m per axis, 0: no limit
    u_min: float = 1e-3        # N: a thrust demand below this keeps the last thrust direction

    def __post_init__(self):
        for name in ("k_R", "k_Omega", "eps"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ParameterError(name, f"must be finite and > 0, got {getattr(self, name)}")
        for name in ("tau_d", "f_min", "f_max", "M_max", "u_min"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ParameterError(name, f"must be finite and >= 0, got {getattr(self, name)}")
        if self.f_max and self.f_max <= self.f_min:
            raise ParameterError("f_max", f"must be > f_min = {self.f_min} N (or 0: no limit), got {self.f_max}")
        if not np.linalg.norm(self.b1) > 0:
            raise ParameterError("b1", "the heading direction must be a non-zero vector")


class AttitudeLaw:
    """The moment law plus the differentiator; the memory dict is everything it remembers."""

    def __init__(self, a: AttitudeParams):
        self.a = a
        self.b1 = normalize(np.asarray(a.b1, dtype=float))

    @staticmethod
    def initial_memory() -> dict:
        return dict(t=None, R_d=None, Omega_d=np.zeros(3), dOmega_d=np.zeros(3), samples=0, b3=E3.copy())

    def desired(self, mem: dict, t: float, u: np.ndarray) -> dict:
        """New memory: R_d from u and the differentiated Omega_d, dOmega_d."""
        a = self.a
        nu = np.linalg.norm(u)
        b3 = u / nu if nu > a.u_min else mem["b3"]
        fallback = mem["R_d"][:, 0] if mem["R_d"] is not None else self.b1
        R_d = desired_attitude(b3, self.b1, fallback)
        new = dict(t=t, R_d=R_d, Omega_d=mem["Omega_d"], dOmega_d=mem["dOmega_d"], samples=mem["samples"] + 1, b3=b3)
        if mem["R_d"] is None or not t > mem["t"]:
            new["samples"] = 1
            return new
        dt = t - mem["t"]
        alpha = dt / (a.tau_d + dt)
        Om = log_so3(mem["R_d"].T @ R_d) / dt
        if mem["samples"] >= 2:
            Om = mem["Omega_d"] + alpha * (Om - mem["Omega_d"])
            dOm = (Om - mem["Omega_d"]) / dt
            new["dOmega_d"] = dOm if mem["samples"] == 2 else mem["dOmega_d"] + alpha * (dOm - mem["dOmega_d"])
        new["Omega_d"] = Om
        new["samples"] = min(new["samples"], 3)
        return new

    def __call__(self, mem: dict, u: np.ndarray, R: np.ndarray, Om: np.ndarray) -> dict:
        a = self.a
        R_d, Om_d, dOm_d = mem["R_d"], mem["Omega_d"], mem["dOmega_d"]
        E = R_d.T @ R
        e_R = 0.5 * vee(E - E.T)
        RtRd = R.T @ R_d
        e_Om = Om - RtRd @ Om_d
        J = a.J_Q
        M = (-(a.k_R / a.eps**2) * e_R - (a.k_Omega / a.eps) * e_Om + cross(Om, J @ Om)
             - J @ (hat(Om) @ RtRd @ Om_d - RtRd @ dOm_d))
        if a.M_max:
            M = np.clip(M, -a.M_max, a.M_max)
        f = max(float(u @ R[:, 2]), a.f_min)
        if a.f_max:
            f = min(f, a.f_max)
        return dict(f=f, M=M, e_R=e_R, e_Omega=e_Om, b3_d=R_d[:, 2])


# -- the block -------------------------------------------------------------------------------------
PARAM_DOC = {
    "k_R": ("N.m", "attitude gain (used as k_R / eps^2)"),
    "k_Omega": ("N.m.s", "angular velocity gain (used as k_Omega / eps)"),
    "eps": ("1", "time-scale factor eps_a of the attitude loop"),
    "tau_d": ("s", "filter time constant of the differentiated Omega_d and dOmega_d (0: none)"),
    "f_min": ("N", "lower thrust limit"),
    "f_max": ("N", "upper thrust limit (0: none)"),
    "M_max": ("N.m", "limit on each moment component (0: none)"),
    "u_min": ("N", "thrust demands smaller than this keep the last thrust direction"),
}


def attitude_interface() -> Interface:
    plant = plant_interface()
    d = AttitudeParams(J_Q=PlantParams().J_Q)
    params = [plant[x] for x in mat("J_Q")]
    params += [Variable(k, "parameter", getattr(d, k), *PARAM_DOC[k]) for k in PARAM_DOC]
    params += variables(vec("b1"), "parameter", list(d.b1), "1", "desired heading: body x axis projected on the plane normal to u")
    params.append(kernel_variable())
    inputs = variables(vec("u"), "input", [0.0, 0.0, 0.0], "N", "desired thrust vector (inertial frame)")
    inputs += [replace(plant[x], name=x.replace("quad[1]", "quad"), causality="input")
               for x in mat("quad[1].R") + vec("quad[1].Omega")]
    outputs = [Variable("quad.f", "output", 0.0, "N", "thrust along the body axis R e3")]
    outputs += variables(vec("quad.M"), "output", [0.0] * 3, "N.m", "body moment")
    outputs += variables(vec("e_R"), "output", [0.0] * 3, "1", "attitude error")
    outputs += variables(vec("e_Omega"), "output", [0.0] * 3, "rad/s", "angular velocity error")
    outputs += variables(vec("b3_d"), "output", [0.0, 0.0, 1.0], "1", "desired thrust axis")
    return Interface(model_name="AttitudeController",
                     description="Geometric attitude controller of one quadrotor (Lee et al. 2010).",
                     variables=tuple(params + inputs + outputs), feedthrough=True, default_step=1e-3)


class AttitudeController(Block):
    """Direct feedthrough. `evaluate` samples u at the block's clock: start_time after setup,
    t + h after do_step(t, h) (a Gauss-Seidel master gives it the inputs of t + h). A second sample
    at the same clock (setup then `get`, a step then `get`, a retried step) replaces the first
    instead of differentiating over a zero interval.
    """

    interface = attitude_interface()
    _U, _R, _OMEGA = vec("u"), mat("quad.R"), vec("quad.Omega")
    _OUT = tuple((name, vec("quad.M" if name == "M" else name)) for name in ("M", "e_R", "e_Omega", "b3_d"))
    _FALLBACK = "the outputs are those for the quadrotor at its desired attitude, not turning,"

    def params(self) -> AttitudeParams:
        J = np.array(self.param_vector(mat("J_Q"))).reshape(3, 3)
        J = PlantParams(J_Q=J).J_Q                      # the plant's checks: symmetric, positive definite
        kw = dict(zip(PARAM_DOC, self.param_vector(PARAM_DOC)))
        return AttitudeParams(J_Q=J, b1=tuple(self.param_vector(vec("b1"))), **kw)

    def build(self) -> None:
        self._law = AttitudeLaw(self.params())

    def setup(self, start_time: float) -> None:
        self.build()
        self._before = self._mem = AttitudeLaw.initial_memory()
        self._clock = float(start_time)
        self.evaluate()

    def do_step(self, t: float, h: float) -> None:
        self._clock = t + h
        self.evaluate()

    def evaluate(self) -> None:
        v, t = self.values, self._clock
        u = np.array([v[k] for k in self._U], dtype=float)
        R = np.array([v[k] for k in self._R], dtype=float).reshape(3, 3)
        Om = np.array([v[k] for k in self._OMEGA], dtype=float)
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(R)) and np.all(np.isfinite(Om))):
            raise self.non_finite(t)
        if self._mem["t"] is None or t != self._mem["t"]:
            self._before = self._mem
        self._mem = self._law.desired(self._before, t, u)
        if self.attitude_not_yet_valid(R, t):
            R, Om = self._mem["R_d"], np.zeros(3)
        out = self._law(self._mem, u, R, Om)
        v["quad.f"] = out["f"]
        for name, names in self._OUT:
            v.update(zip(names, out[name].tolist()))

    @staticmethod
    def non_finite(t: float) -> NumericalError:
        return NumericalError(f"AttitudeController: non-finite input at t = {t:.6g} s")

    def attitude_not_yet_valid(self, R: np.ndarray, t: float) -> bool:
        """Block.not_yet_valid for the attitude input: False if quad.R is a rotation."""
        problem = manifold_problem("quad.R", R, "R")
        return self.not_yet_valid(problem and f"{problem} (t = {t:.6g} s)", self._FALLBACK)

    def memory(self) -> dict:
        """The differentiator's memory now, as AttitudeLaw's dict."""
        return self._mem

    def hidden_state(self):
        if not self.initialized:
            return None
        return {"before": self._before, "mem": self._mem, "clock": self._clock}

    def restore_hidden_state(self, hidden) -> None:
        if hidden is not None:
            self.build()
            self._clock = hidden["clock"]
            self._before, self._mem = hidden["before"], hidden["mem"]
