"""The control blocks wired to the reduced plant by signal name, Gauss-Seidel at 1 ms: the whole
chain Reference -> LoadController -> 4 x AttitudeController -> PlantReduced (and Disturbance).

Each property is shown on the C models (the same chain as a scenario, run by the master) and, in
the slow suite, on the numpy blocks wired by hand here, with the same bounds.

Gains: the co-simulation set of docs/control.md (k_x = k_v = k_R = k_Omega = 20), because with the
paper's k_v = 600 the load loop has a 599 rad/s mode that the attitude loops cannot follow at 1 ms.
"""
from __future__ import annotations

import numpy as np
import pytest

from components.control.attitude import AttitudeController
from components.control.disturbance import Disturbance
from components.control.load_block import LoadController
from components.control.reference import Reference
from components.interface import vec
from components.plant.block import ReducedPlant

H = 1e-3
START = (1.5, 2.5, 2.5)                               # the paper's initial load position
COSIM = {"k_x": 20.0, "k_v": 20.0, "k_R": 20.0, "k_Omega": 20.0}


class Stack:
    def __init__(self, ref=(), dist=()):
        self.plant, self.ref, self.dist, self.ctrl = ReducedPlant(), Reference(), Disturbance(), LoadController()
        self.att = [AttitudeController() for _ in range(4)]
        for k, x in zip(vec("init.load.x"), START):
            self.plant.set(k, x)
        for block, params in ((self.ref, dict(ref)), (self.dist, dict(dist)), (self.ctrl, COSIM)):
            for k, x in params.items():
                block.set(k, x)
        for b in (self.plant, self.ref, self.dist):
            b.initialize(0.0)
        self.wire_ctrl(), self.ctrl.initialize(0.0)
        self.wire_att(), [a.initialize(0.0) for a in self.att]
        self.wire_plant()

    # inputs take the output of the same name; instance j's quad.X is the plant's quad[j].X
    def wire_ctrl(self):
        for v in self.ctrl.interface.of("input"):
            src = self.plant if v.name in self.plant.interface else self.ref
            self.ctrl.set(v.name, src.get(v.name))

    def wire_att(self):
        for j, a in enumerate(self.att, 1):
            for v in a.interface.of("input"):
                name = v.name.replace("quad.", f"quad[{j}].") if v.name.startswith("quad.") else \
                    f"ctrl.u[{j},{v.name[2]}]"
                a.set(v.name, (self.plant if name.startswith("quad") else self.ctrl).get(name))

    def wire_plant(self):
        for v in self.plant.interface.of("input"):
            if v.name.startswith("dist."):
                self.plant.set(v.name, self.dist.get(v.name))
            else:
                j = int(v.name[5])
                self.plant.set(v.name, self.att[j - 1].get(v.name.replace(f"quad[{j}].", "quad.")))

    def step(self, t):
        for b in (self.plant, self.ref, self.dist):
            b.step(t, H)
        self.wire_ctrl(), self.ctrl.step(t, H)
        self.wire_att(), [a.step(t, H) for a in self.att]
        self.wire_plant()

    def errors(self):
        return (np.linalg.norm([self.ctrl.get(k) for k in vec("ctrl.e_x")]),
                np.linalg.norm([self.ctrl.get(k) for k in vec("ctrl.e_R")]))


RAMP = {"ramp_time": 5.0, "ramp_from_point": True, **dict(zip(vec("ramp_from"), START))}
CHAIN = """\
stop_time = 1.0
step = 0.001
coupling = "gauss-seidel"
[instances.ref]
model = "Reference"
parameters = {{ ramp_time = 5.0, ramp_from_point = true, ramp_from = [1.5, 2.5, 2.5] }}
[instances.plant]
model = "PlantReduced"
parameters = {{ "init.load.x" = [1.5, 2.5, 2.5] }}
{disturbance}
[instances.ctrl]
model = "LoadController"
parameters = {{ k_x = 20.0, k_v = 20.0, k_R = 20.0, k_Omega = 20.0 }}
[instances.att]
model = "AttitudeController"
per_quadrotor = true
[record]
interval = 0.001
variables = ["ctrl.ctrl.e_x[*]", "ctrl.ctrl.e_R[*]"]
"""
DISTURBANCE = {False: 'inputs = { "dist.*" = 0.0 }',
               True: '[instances.dist]\nmodel = "Disturbance"\nparameters = { profile = "paper" }'}


def worst_errors(kind: str, tmp_path, disturbed: bool) -> np.ndarray:
    """max over 1 s of |e_x| and |e_R|: the C models through the master, or the blocks wired here."""
    if kind == "blocks":
        s = Stack(ref=RAMP, dist={"profile": "paper"} if disturbed else {})
        worst = np.zeros(2)
        for k in range(1000):
            s.step(k * H)
            worst = np.maximum(worst, s.errors())
        return worst
    from fmpy.util import read_csv

    from orchestrator.run import run_scenario
    text = CHAIN.format(disturbance=DISTURBANCE[disturbed])
    path = tmp_path / "chain.toml"
    path.write_text(text)
    r = run_scenario(path, tmp_path / "run", [], "direct")
    assert r.status == "ok", r.error
    res = read_csv(r.csv)
    norm = [np.linalg.norm([res[f"ctrl.ctrl.{e}[{i}]"] for i in (1, 2, 3)], axis=0) for e in ("e_x", "e_R")]
    return np.array([n[1:].max() for n in norm])   # after the start, as the blocks' loop samples


KINDS = ["c-models", pytest.param("blocks", marks=pytest.mark.slow)]


@pytest.mark.parametrize("kind", KINDS)
def test_full_stack_tracks_the_paper_trajectory_after_a_smooth_start(kind, tmp_path):
    """Starting at the paper's initial position with the reference starting there too (5 s ramp),
    the errors stay at the level the 1 ms sampling leaves (measured 1.1e-5 m and 6e-7 over 1 s)."""
    worst = worst_errors(kind, tmp_path, disturbed=False)
    assert worst[0] <= 1e-4 and worst[1] <= 1e-5


@pytest.mark.parametrize("kind", KINDS)
def test_paper_disturbance_leaves_a_bounded_error_of_the_predicted_size(kind, tmp_path):
    """The controller does not know the disturbance: the load error then obeys
    m_L (de_v + k_v e_v + k_x e_x) ~ F_d and J_L de_Omega + k_Omega e_Omega + k_R e_R ~ M_d, with static
    gains 1/(m_L k_x) and 1/k_R. Over 1 s, |F_d| <= 1.12 N and |M_d| <= 0.68 N m give the bounds
    0.028 m and 0.034: an overdamped loop's impulse response is positive, so |e| <= static gain x
    max |input| (measured 0.015 m and 0.006). The lower limit shows the disturbance acts."""
    worst = worst_errors(kind, tmp_path, disturbed=True)
    assert 0.1 * 1.12 / 40 <= worst[0] <= 1.12 / 40 and worst[1] <= 0.68 / 20
