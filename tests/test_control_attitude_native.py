"""The bound that holds the AttitudeController's C model (attitude_law.c; run as the native FMU by
tests/test_native_attitude_controller.py) to the block, the numpy reference, and the random
sequences it is held on.

Both run the same formulas in the same order, so they differ by rounding only: numpy's 3x3 products and
norms may sum in another order or fuse multiply-adds (BLAS), C does neither (-ffp-contract=off).
Tolerances: |native - numpy| <= TOL U * scale, U = 2.2e-16 the double rounding unit, TOL = 32, with the
scale of each quantity from how the formulas propagate a rounding error (c: below):
  b3_d = u / |u|                        1
  f = u . R e3                          |u|
  R_d, e_R                              c
  Omega_d (a difference of R_d over dt) c / dt
  dOmega_d (a second one)               c / dt^2
  e_Omega = Omega - R^T R_d Omega_d     s = 1 + |Omega| + |Omega_d| + c / dt
  M: the gains amplify those errors: k_R / eps^2 (up to 2500 here) e_R's, k_Omega / eps e_Omega's,
     |J| the feedforward J (hat(Omega) R^T R_d Omega_d - R^T R_d dOmega_d):
                                        (k_R / eps^2) c + (k_Omega / eps) s + |J| (s (|Omega| + 1) + c / dt^2)
dt is the smallest step so far. c is the largest amplification so far (the filters carry an error on):
1 / |b3 x heading| (desired_attitude normalizes b2 = b3 x heading) times k + |dk/dth|, k = th / sin(th)
(log_so3 of the turn th between consecutive R_d; `conditioning`). Measured maxima over 400 seeded sequences (seeds
0-399), in U * scale: R_d 1.9, dOmega_d 1.3, e_R 1.1, M 1.0, f 1.0, b3_d 1.0, Omega_d 0.8, e_Omega 0.8.
TOL = 32 is 16 times the largest, so that another BLAS passes, and far below any error of the law:
mutations of attitude.c (a wrong sample count, the same-clock rule dropped, the heading order, a limit
or the dOmega_d feedforward dropped, tau_d off by 1e-4) moved the outputs by 1e9 TOL or more, and
dropping log_so3's th^2 / 6 (a relative 1.7e-9 at most) by 19 TOL. Sequences with c > 1e4 (a turn
within about 0.02 rad of pi, where log_so3 is undefined) are left out of the random test: 2 of 400.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from components.control.attitude import PARALLEL_TOL, AttitudeController
from components.interface import mat, vec
from components.manifold import MANIFOLD_TOL, expm_so3, normalize
from fmus.state_codec import decode, encode

U = np.finfo(float).eps
TOL = 32                          # in units of U, on the scales of the module docstring
COND_MAX = 1e4                    # sequences amplifying rounding by more are left out (module docstring)
OUTPUTS = [v.name for v in AttitudeController.interface.of("output")]
HOVER = np.array([0.0, 0.0, 0.755 * 9.81])
ROTATION_FLAG_TOL = MANIFOLD_TOL - 1e-12    # attitude_law.h: quad.R is flagged for the exact check from here


def feed(b, u, R, Om):
    for names, x in ((vec("u"), u), (mat("quad.R"), np.asarray(R).ravel()), (vec("quad.Omega"), Om)):
        for k, xi in zip(names, x):
            b.set(k, float(xi))


def outputs(b) -> dict:
    return {name: b.get(name) for name in OUTPUTS}


def controller(kernel: str, **params) -> AttitudeController:
    b = AttitudeController()
    b.set("kernel", kernel)
    for k, x in params.items():
        b.set(k, x)
    return b


def random_params(rng) -> dict:
    """Gains around the defaults, the limits on or off, the filter on or off, a random heading."""
    p = dict(k_R=rng.uniform(0.1, 1.0), k_Omega=rng.uniform(0.02, 0.3), eps=rng.uniform(0.02, 0.1),
             tau_d=rng.choice([0.0, rng.uniform(1e-3, 2e-2)]), u_min=rng.choice([1e-3, 0.5]))
    if rng.random() < 0.5:
        p.update(f_min=rng.uniform(0.0, 2.0), M_max=rng.uniform(0.01, 0.3))
        p["f_max"] = p["f_min"] + rng.uniform(1.0, 8.0)
    b1 = rng.normal(size=3) if rng.random() < 0.5 else np.array([1.0, 0.0, 0.0])
    p.update({f"b1[{i}]": float(x) for i, x in enumerate(b1, 1)})
    return p


def random_events(rng, n: int, b1: np.ndarray) -> list:
    """(kind, h, u, R, Omega): 'step' with step size h, or 'again' (new inputs at the same clock:
    `get` after setting them). u: random, turning smoothly, below u_min, zero, along the heading (the
    fallback heading) or a jump, each between two smooth ones. The jumps and the heading's sign keep the
    thrust axis within 90 deg of the smooth demand's: a thrust axis jumping onto the heading from more
    than 90 deg away turns R_d by pi exactly (b2 reverses), where log_so3 is undefined and both kernels
    give rounding noise."""
    events, axis0, base = [], rng.normal(size=3), rng.normal(size=3) * 3 + HOVER
    w = rng.normal(size=3) * rng.choice([7.0, 0.3])      # slow: turns below 1e-4 rad, log_so3 near 0
    r = 1.0
    for k in range(n):
        t = k * 1e-3
        u = smooth = base + 2.0 * np.sin(w * t)
        r = rng.random() if r >= 0.15 else 1.0
        if r < 0.05:
            u = rng.normal(size=3) * 1e-4               # below u_min: keeps the last direction
        elif r < 0.08:
            u = np.zeros(3)
        elif r < 0.12:
            u = 4.0 * np.sign(b1 @ smooth) * b1 / np.linalg.norm(b1)
        elif r < 0.15:
            u = rng.normal(size=3) * 10.0
            u = u * np.sign(u @ smooth)
        R = expm_so3(axis0 + rng.normal(size=3) * 0.3 * (k % 3))
        Om = rng.normal(size=3) * rng.choice([0.0, 0.5, 5.0])
        kind = "again" if rng.random() < 0.15 else "step"
        h = rng.choice([1e-3, 2e-3, rng.uniform(1e-4, 5e-3)])
        events.append((kind, h, u, R, Om))
    return events


def memories(b) -> tuple[dict, dict]:
    """The differentiator's two memories (before, mem) as the numpy law's dicts."""
    h = b.hidden_state()
    return h["before"], h["mem"]


def run(kernel: str, params: dict, events, t0: float = 0.0):
    """After initialisation and after each event: outputs, memories, the smallest step so far, u, Omega."""
    b = controller(kernel, **params)
    _, h, u, R, Om = events[0]
    feed(b, u, R, Om)
    b.initialize(t0)
    t, dt_min = t0, np.inf
    seen = [(outputs(b), memories(b), dt_min, u, Om)]
    for kind, h, u, R, Om in events[1:]:
        feed(b, u, R, Om)
        if kind == "step":
            b.step(t, h)
            t, dt_min = t + h, min(dt_min, h)
        seen.append((outputs(b), memories(b), dt_min, u, Om))
    return b, seen


def rotation_angle(before: dict, mem: dict) -> float:
    """The angle between the two desired attitudes the differentiator takes the log of (0: none)."""
    if before["R_d"] is None or not mem["t"] > before["t"]:
        return 0.0
    return float(np.arccos(np.clip(0.5 * (np.trace(before["R_d"].T @ mem["R_d"]) - 1.0), -1.0, 1.0)))


def conditioning(before: dict, mem: dict, b1: np.ndarray) -> tuple[int, float]:
    """Which heading desired_attitude took for mem's R_d (0: b1, 1: the fallback, 2: a coordinate axis),
    and by how much the step amplifies rounding: 1 / |b3 x heading| (b2's normalization) times log_so3's
    k + |dk/dth| for the turn th between the two R_d (log_so3 = k(th) vee(R), k = th / sin th: an error
    U in vee(R) gives k U, one in the trace U / sin th in th, so k' U in the result)."""
    b3 = mem["b3"]
    fallback = before["R_d"][:, 0] if before["R_d"] is not None else b1
    for which, heading in enumerate((b1, fallback, np.eye(3)[np.argmin(np.abs(b3))])):
        n = np.linalg.norm(np.cross(b3, heading))
        if n >= PARALLEL_TOL:
            break
    th = rotation_angle(before, mem)
    k = th / np.sin(th) if th > 1e-4 else 1.0
    dk = (np.sin(th) - th * np.cos(th)) / np.sin(th)**2 if th > 1e-4 else th / 3.0
    return which, (k + abs(dk)) / n


def heading(params: dict) -> np.ndarray:
    return normalize(np.array([params.get(f"b1[{i}]", x) for i, x in enumerate((1.0, 0.0, 0.0), 1)]))


def deviations(params: dict, a, b) -> dict:
    """max |native - numpy| / scale per quantity over a run, in units of U (scales: module docstring)."""
    J = np.array([params.get(k, AttitudeController.interface[k].start) for k in mat("J_Q")]).reshape(3, 3)
    kR, kOm, eps, nJ = params["k_R"], params["k_Omega"], params["eps"], np.linalg.norm(J, 2)
    worst, c = {}, 1.0
    for (out_a, mem_a, dt, u, Om), (out_b, mem_b, *_) in zip(a, b):
        for m_a, m_b in zip(mem_a, mem_b):
            assert (m_a["samples"], m_a["t"]) == (m_b["samples"], m_b["t"])
        c = max(c, conditioning(*mem_b, heading(params))[1])      # remembered: the filters carry errors on
        mem_a, mem_b = mem_a[1], mem_b[1]
        c_dt = 0.0 if np.isinf(dt) else c / dt
        nOm, nOmd = np.linalg.norm(Om), np.linalg.norm(mem_b["Omega_d"])
        s_om = 1.0 + nOm + nOmd + c_dt
        scales = {"b3_d": 1.0, "e_R": c, "e_Omega": s_om, "quad.f": max(np.linalg.norm(u), 1.0),
                  "quad.M": kR / eps**2 * c + kOm / eps * s_om + nJ * (s_om * (nOm + 1.0) + c_dt / dt)}
        for name, scale in scales.items():
            names = [name] if name == "quad.f" else vec(name)
            worst[name] = max(worst.get(name, 0.0), max(abs(out_a[k] - out_b[k]) for k in names) / scale / U)
        if mem_b["R_d"] is not None:
            for name, scale in (("R_d", c), ("Omega_d", max(c_dt, 1.0)), ("dOmega_d", max(c_dt / dt, 1.0))):
                worst[name] = max(worst.get(name, 0.0), np.max(np.abs(mem_a[name] - mem_b[name])) / scale / U)
    return worst


def sequence(seed: int, n: int = 60):
    rng = np.random.default_rng(seed)
    params = random_params(rng)
    return params, random_events(rng, n, np.array([params[f"b1[{i}]"] for i in (1, 2, 3)]))


def test_random_sequences_take_every_branch():
    """The 120 seeded sequences of 60 events that test_native_attitude_controller.py holds the C model to
    the block on, the limits on or off, tau_d 0 or not (module docstring: tolerances, measured maxima,
    the sequences left out): every branch of the law is taken."""
    left_out, seen = 0, dict.fromkeys(("M at M_max", "f at f_min", "f at f_max", "u below u_min",
                                                   "again", "tau_d = 0", "samples = 3", "fallback heading",
                                                   "small angle"), 0)
    for seed in range(120):
        params, events = sequence(seed)
        _, ref = run("numpy", params, events)
        if max(conditioning(*m, heading(params))[1] for _, m, *_ in ref) > COND_MAX:
            left_out += 1
            continue
        for (out, mems, _, u, _), (kind, *_) in zip(ref, events):
            M = np.array([out[k] for k in vec("quad.M")])
            seen["M at M_max"] += bool(params.get("M_max")) and np.max(np.abs(M)) == params["M_max"]
            seen["f at f_min"] += out["quad.f"] == params.get("f_min", 0.0)
            seen["f at f_max"] += out["quad.f"] == params.get("f_max")
            seen["u below u_min"] += np.linalg.norm(u) <= params["u_min"]
            seen["again"] += kind == "again"
            seen["tau_d = 0"] += params["tau_d"] == 0.0
            seen["samples = 3"] += mems[1]["samples"] == 3
            seen["fallback heading"] += conditioning(*mems, heading(params))[0] == 1
        seen["small angle"] += sum(0.0 < rotation_angle(*m) < 1e-4 for _, m, *_ in ref)
    assert left_out <= 3, left_out
    assert min(seen.values()) >= 20, seen                 # every branch was taken, many times


def started(kernel: str, steps: int = 3, **params) -> AttitudeController:
    b = controller(kernel, **params)
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    R = expm_so3(np.array([0.2, -0.1, 0.05]))
    for k in range(steps):
        feed(b, HOVER + [0.1 * k, 0.0, 0.0], R, np.array([0.1, 0.0, -0.2]))
        b.step(k * 1e-3, 1e-3)
    return b


def scaled(axis: int, err: float) -> np.ndarray:
    """I with one axis scaled so that max |R^T R - I| = err (to rounding)."""
    R = np.eye(3)
    R[axis, axis] = np.sqrt(1.0 + err)
    return R


OFF = {"zero": np.zeros((3, 3)), "1.001 I": 1.001 * np.eye(3), "-I": -np.eye(3), "reflection": np.diag([1.0, 1.0, -1.0]),
       "just outside": scaled(1, 1.5e-6)}




def test_state_round_trip_through_the_fmu_encoding():
    """get_state, JSON (as the python flavour's adapter stores it), set_state into the same and a fresh
    block: the continuation is identical."""
    def drive(b, k0, k1):
        seen = []
        for k in range(k0, k1):
            feed(b, HOVER + [np.sin(0.1 * k), 0.0, 0.0], expm_so3(np.array([0.01 * k, 0.0, 0.02])), np.array([0.1, 0.0, -0.2]))
            b.step(k * 1e-3, 1e-3)
            seen.append(outputs(b))
        return seen

    b = started("numpy")
    drive(b, 3, 10)
    state = json.loads(json.dumps(encode(b.get_state())))
    assert memories(b)[1]["samples"] == 3
    first = drive(b, 10, 30)
    for target in (b, AttitudeController()):
        target.set_state(decode(state))
        assert drive(target, 10, 30) == first
    fresh = AttitudeController()                    # a state taken before initialisation
    fresh.set_state(decode(json.loads(json.dumps(encode(controller("numpy").get_state())))))
    assert not fresh.initialized


def test_kernel_parameter_is_the_backends_choice():
    """The block is the numpy implementation whatever `kernel` says (the C model refuses a bad one:
    tests/test_native_attitude_controller.py)."""
    assert AttitudeController.interface["kernel"].start == "native"
    b = controller("fortran")
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    assert b.get("quad.f") == HOVER[2]
