"""The plant's numpy and C kernels compared: the parameter cases, the output families and the rounding
bound (components/test_plant_native.py derives it)."""
from __future__ import annotations

import re

import numpy as np

from components.interface import mat
from components.manifold import expm_so3
from components.plant.params import PAPER_J_L, PlantParams, cable_from_eps


EPS = 2.0**-52
C = 16.0


def cable(eps, damped=True):
    k, c = cable_from_eps(eps)
    return k, (c if damped else 0.0)


# inertias whose principal axes are not the body axes (the kernel's V_L, V_Q are then no permutations),
# with distinct eigenvalues: within a repeated one's plane the principal axes are arbitrary, and
# the C model's eigensolver and numpy's pick different ones (tests/fmus/test_native_plant.py says why
# that is not rounding)
TILT = expm_so3(np.array([0.3, -0.5, 0.7]))
TILTED_J_Q = np.diag([0.005, 0.006, 0.012])
TILTED = {"J_L": TILT @ PAPER_J_L @ TILT.T, "J_Q": TILT.T @ TILTED_J_Q @ TILT}


def params_of(case) -> dict:
    k, c = cable(case["eps"], case.get("damped", True))
    prm = {"cable.k": k, "cable.c": c, "cable.tension_only": case.get("tension_only", False),
           "integrator.order": case.get("order", 0)}
    if "max_step" in case:
        prm["integrator.max_step"] = case["max_step"]
    if case.get("tilted"):
        for name, J in TILTED.items():
            prm.update(zip(mat(name), J.ravel().tolist()))
    return prm


def plant_params(prm, n=4) -> PlantParams:
    kw = {name: np.array([prm[x] for x in mat(name)]).reshape(3, 3) for name in TILTED if f"{name}[1,1]" in prm}
    return PlantParams.paper(n, k=prm["cable.k"], c=prm["cable.c"], tension_only=prm["cable.tension_only"], **kw)


def families(block) -> dict[str, list[int]]:
    """Output index lists by family: cable[2].q[3] -> cable.q, quad[1].R[1,2] -> quad.R."""
    out: dict[str, list[int]] = {}
    for i, v in enumerate(block.interface.of("output")):
        out.setdefault(re.sub(r"\[[^\]]*\]", "", v.name), []).append(i)
    return out


def rounding_unit(A, block, p) -> float:
    """EPS (1 + KAPPA) of the numpy run A (outputs by step) of block."""
    fam = families(block)
    T_hover = (p.m_Q + p.m_L / p.n) * p.g         # the scale when every cable is slack (T_max = 0)
    T_max = max(np.abs(A[:, fam["cable.tension"]]).max(), T_hover)
    X = np.abs(A[:, fam["load.x"] + fam["quad.x"]]).max()
    return EPS * (1.0 + p.k * X / T_max)


def worst(pairs: dict, unit: float) -> tuple[float, str]:
    """The largest |got - ref| over ref's scale, in units of `unit`, of name -> (ref, got) arrays."""
    out = (0.0, "")
    for name, (ref, got) in pairs.items():
        scale = np.abs(ref).max()
        out = max(out, (np.abs(ref - got).max() / (scale if scale > 0 else 1.0) / unit, name))
    return out
