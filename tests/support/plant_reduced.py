"""PlantReduced's block and native FMU run side by side, and the bound they are held to
(fmus/test_native_plant_reduced.py)."""
from __future__ import annotations

import math
import re

import numpy as np

from fmus.registry import make_block


NAME = "PlantReduced"
EPS = 2.0**-52
POLAR = 32.0
H = 2e-3                      # two sub-steps of the default integrator.max_step = 1e-3


def hover_thrust(n: int) -> float:
    """(m_Q + m_L / n) g of the default plant (HOVER_THRUST for n = 4, exactly)."""
    return (0.755 + 2.0 / n) * 9.81


nan, inf = float("nan"), float("inf")


def swaying(k: int, n: int = 4) -> dict:
    """Hover thrust with 5 % sinusoids and small moments (n quadrotors)."""
    t = k * H
    u = {f"quad[{j}].f": hover_thrust(n) * (1 + 0.05 * math.sin(2 * math.pi * 5 * t + j)) for j in range(1, n + 1)}
    for j in range(1, n + 1):
        for i in range(1, 4):
            u[f"quad[{j}].M[{i}]"] = 1e-3 * math.sin(2 * math.pi * 2 * t + i + j)
    return u


HOVER = {"init.load.x[3]": 1.0}
_C, _S = math.cos(0.2), math.sin(0.2)
MOVING = {**HOVER, "init.load.v[1]": 0.5, "init.load.v[3]": -0.2, "init.load.Omega[1]": -0.2,
          "init.load.Omega[3]": 0.3, "init.cable[1].omega[1]": 15.0, "init.cable[3].omega[2]": -0.3,
          "init.quad[2].Omega[1]": 40.0, "init.quad[4].Omega[3]": -30.0, "init.quad[4].Omega[1]": 5.0,
          "init.quad[3].R[2,2]": _C, "init.quad[3].R[2,3]": -_S, "init.quad[3].R[3,2]": _S, "init.quad[3].R[3,3]": _C}


def block_with(params: dict, u0: dict, name: str = NAME):
    b = make_block(name)
    for name, x in {**params, **u0}.items():
        b.set(name, x)
    return b


def outputs_of(b) -> list[float]:
    return [b.get(v.name) for v in b.interface.of("output")]


def run_block(params: dict, inputs, steps: int, name: str = NAME) -> tuple[np.ndarray, list[str]]:
    """Outputs per step (row 0: after initialisation) and the warnings."""
    b = block_with(params, inputs(0), name)
    b.initialize(0.0)
    rows = [outputs_of(b)]
    for k in range(steps):
        for name, x in inputs(k).items():
            b.set(name, x)
        b.step(k * H, H)
        rows.append(outputs_of(b))
    return np.array(rows), b.drain_warnings()


def start_fmu(inst, params: dict, inputs) -> None:
    inst.set_values(inputs(0))
    inst.init(**params)


def set_inputs(inst, u: dict) -> None:
    """One fmi2SetReal for all of u (Instance.set_values makes one call per value)."""
    inst.fmu.setReal([inst.vars[name].valueReference for name in u], list(u.values()))


def run_fmu(inst, inputs, k0: int, steps: int) -> list[list[float]]:
    rows = []
    for k in range(k0, k0 + steps):
        set_inputs(inst, inputs(k))
        inst.fmu.doStep(k * H, H)
        rows.append(inst.reals(inst.outputs))
    return rows


def families(name: str = NAME) -> dict[str, list[int]]:
    """Output index lists by family: cable[2].q[3] -> cable.q, quad[1].R[1,2] -> quad.R."""
    out: dict[str, list[int]] = {}
    for i, v in enumerate(make_block(name).interface.of("output")):
        out.setdefault(re.sub(r"\[[^\]]*\]", "", v.name), []).append(i)
    return out


def kappa(params: dict, inputs, monkeypatch, name: str = NAME) -> float:
    """The condition number of reduced_accelerations' system at the case's start."""
    seen = []
    solve = np.linalg.solve

    def spy(A, b):
        if A.shape[0] > 3:
            seen.append(np.linalg.cond(A))
        return solve(A, b)
    with monkeypatch.context() as mp:
        mp.setattr(np.linalg, "solve", spy)
        block_with(params, inputs(0), name).initialize(0.0)
    assert seen
    return max(seen)


def deviation(A: np.ndarray, B: np.ndarray, model: str = NAME) -> tuple[float, str]:
    """The largest |native - numpy| over each output family's scale; a family that is 0 throughout
    (cable.dl) must be equal."""
    out = (0.0, "")
    for name, ix in families(model).items():
        scale, dev = np.abs(A[:, ix]).max(), np.abs(A[:, ix] - B[:, ix]).max()
        out = max(out, (dev / scale if scale > 0 else (0.0 if dev == 0 else inf), name))
    return out
