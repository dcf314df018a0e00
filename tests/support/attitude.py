"""The attitude controller's C law against the numpy law: tolerances, random sequences and their
conditioning (components/test_control_attitude_native.py explains the bound)."""
from __future__ import annotations

import functools

import numpy as np

from components.control.attitude import PARALLEL_TOL, AttitudeController
from components.interface import mat, vec
from components.manifold import MANIFOLD_TOL, expm_so3, normalize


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


@functools.lru_cache(maxsize=None)
def reference_run(seed: int) -> tuple:
    """(params, events, what run("numpy", ...) saw) for sequence(seed), made once per process: the branch
    census (components/test_control_attitude_native.py) and the C model's comparison with the block
    (fmus/test_native_attitude_controller.py) read the same runs, which xdist_group("attitude_sequences")
    keeps on one worker. Read-only."""
    params, events = sequence(seed)
    return params, events, run("numpy", params, events)[1]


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


def scaled(axis: int, err: float) -> np.ndarray:
    """I with one axis scaled so that max |R^T R - I| = err (to rounding)."""
    R = np.eye(3)
    R[axis, axis] = np.sqrt(1.0 + err)
    return R


OFF = {"zero": np.zeros((3, 3)), "1.001 I": 1.001 * np.eye(3), "-I": -np.eye(3), "reflection": np.diag([1.0, 1.0, -1.0]),
       "just outside": scaled(1, 1.5e-6)}
