"""External disturbance on the load (the Disturbance block): dist.F (inertial) and dist.M (load frame).

The paper's disturbance subsection (sec_dist) adds Delta x_L to the translational equation m_eff (dv_L + g e3) = ... and
Delta R_L to the load's rotational equation J_eff dOmega_L + ... = ..., which is a force on the load
in the inertial frame and a moment on the load in its body frame: exactly the plant's dist.F and
dist.M (components/plant: F_d enters the load's momentum, M_d its body angular momentum).

Profiles (parameter `profile`):
- "none":     zero;
- "paper":    Numerical Validation, F = [0.5 sin(0.43t), 0.5 cos(0.21t), 0.2 sin(0.75t) - exp(-t)] N,
              M = [0.2 + 0.45 sin(3t), 0.3 - 0.65 cos(1.4t), 0.05 sin(2.1t)] N m (SI units assumed);
- "constant": const.F, const.M;
- "table":    a CSV file (`table.file`) with a header naming the columns time, F1, F2, F3, M1, M2,
              M3 in any order, one row per time, times strictly increasing; values are interpolated
              linearly in time and held at the first / last row outside the table. Blank lines and
              lines starting with '#' are skipped. Only a regular file is read, of at most
              `table.max_bytes` (64 MiB unless set), and messages about it quote nothing of it but
              the column names.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..block import Block
from ..errors import ParameterError
from ..interface import Interface, Variable, variables, vec
from ..plant.interface import plant_interface
from ..tables import read_table

PROFILES = ("none", "paper", "constant", "table")
COLUMNS = ("time", "F1", "F2", "F3", "M1", "M2", "M3")
FILE = "table.file"
MAX_BYTES = "table.max_bytes"
MAX_BYTES_DEFAULT = 64 * 2**20     # far beyond any table of a sensible length (a row every ms for hours)


def paper_disturbance(t: float) -> tuple[np.ndarray, np.ndarray]:
    F = np.array([0.5 * math.sin(0.43 * t), 0.5 * math.cos(0.21 * t), 0.2 * math.sin(0.75 * t) - math.exp(-t)])
    M = np.array([0.2 + 0.45 * math.sin(3.0 * t), 0.3 - 0.65 * math.cos(1.4 * t), 0.05 * math.sin(2.1 * t)])
    return F, M


class Profile:
    def __init__(self, kind: str, F: np.ndarray, M: np.ndarray, path: str = "", max_bytes: int = MAX_BYTES_DEFAULT):
        if kind not in PROFILES:
            raise ParameterError("profile", f"unknown profile {kind!r}; allowed: {', '.join(PROFILES)}")
        self.kind, self.F, self.M = kind, F, M
        self.table = read_table(path, COLUMNS, max_bytes, MAX_BYTES, FILE) if kind == "table" else None

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if self.kind == "paper":
            return paper_disturbance(t)
        if self.kind == "constant":
            return self.F, self.M
        if self.kind == "table":
            tab = self.table
            x = np.array([np.interp(t, tab[:, 0], tab[:, k]) for k in range(1, 7)])
            return x[:3], x[3:]
        return np.zeros(3), np.zeros(3)


def _interface() -> Interface:
    plant = plant_interface()
    p = [Variable("profile", "parameter", "none", "", f"one of {', '.join(PROFILES)}", "String")]
    p += variables(vec("const.F"), "parameter", [0.0] * 3, "N", "constant force (profile 'constant', inertial frame)")
    p += variables(vec("const.M"), "parameter", [0.0] * 3, "N.m", "constant moment (profile 'constant', load frame)")
    p.append(Variable(FILE, "parameter", "", "", "CSV file with columns time,F1,F2,F3,M1,M2,M3 (profile 'table')",
                      "String"))
    p.append(Variable(MAX_BYTES, "parameter", MAX_BYTES_DEFAULT, "", "the largest table.file read, in bytes", "Integer"))
    out = [replace(plant[x], causality="output") for x in vec("dist.F") + vec("dist.M")]
    return Interface(model_name="Disturbance", description="Disturbance force and moment on the load.",
                     variables=tuple(p + out), feedthrough=False, default_step=1e-3, default_stop=40.0)


class Disturbance(Block):
    """No inputs: publishes at start_time, then at t + h after each step."""

    interface = _interface()

    def profile(self) -> Profile:
        v = self.values
        for name in ("profile", FILE):
            if not isinstance(v[name], str):
                raise ParameterError(name, f"must be a string, got {v[name]!r}")
        F, M = np.array(self.param_vector(vec("const.F"))), np.array(self.param_vector(vec("const.M")))
        cap = v[MAX_BYTES]
        if isinstance(cap, bool) or not isinstance(cap, int) or cap < 1:
            raise ParameterError(MAX_BYTES, f"must be a whole number of bytes >= 1, got {cap!r}")
        return Profile(v["profile"], F, M, v[FILE], cap)

    def setup(self, start_time: float) -> None:
        self._profile = self.profile()
        self.publish(start_time)

    def do_step(self, t: float, h: float) -> None:
        self.publish(t + h)

    def publish(self, t: float) -> None:
        F, M = self._profile(t)
        self.values.update(zip(vec("dist.F"), F.tolist()))
        self.values.update(zip(vec("dist.M"), M.tolist()))

    def restore_hidden_state(self, hidden) -> None:
        # the table is re-read from its file: a state holds values, not the parsed table
        if self.initialized and not hasattr(self, "_profile"):
            self._profile = self.profile()
