"""Every registered FMU, as another tool would drive it: exact state save/restore (in memory and
serialised), and independence of several instances and models in one host process."""
from __future__ import annotations

import math

import pytest

from fmus.registry import FMUS

HOVER = 12.31155  # N per quadrotor: (m_Q + m_L / 4) g with the plant's defaults
# Values a model needs to run 2 s from its start values (any other model runs on its defaults)
SETTINGS = {
    "ToyFaulty": {"fail_time": 10.0},
    "ToyIntegrator": {"u": 0.5},
    "ToyGain": {"u": 0.5},
    "Plant": {f"quad[{j}].f": HOVER for j in range(1, 5)},
    "PlantReduced": {f"quad[{j}].f": HOVER for j in range(1, 5)},
    "AttitudeController": {"u[3]": HOVER},
}


def _outputs(inst) -> list:
    return inst.get(*inst.outputs) if len(inst.outputs) > 1 else [inst.get(*inst.outputs)]


def _run(inst, k0: int, k1: int, h: float) -> list:
    rows = []
    for k in range(k0, k1):
        inst.fmu.doStep(k * h, h)
        rows.append(_outputs(inst))
    return rows


@pytest.mark.parametrize("name", sorted(FMUS))
def test_state_saved_at_1_s_restores_exactly(registered_fmus, open_fmu, name):
    """Run to 1 s, save the state (in memory and serialised), run to 2 s; restore each, run to 2 s
    again: the same outputs, bit for bit."""
    from fmpy import read_model_description
    path = registered_fmus / f"{name}.fmu"
    h = read_model_description(str(path)).defaultExperiment.stepSize
    h = float(h) if h else 0.01
    n = round(1.0 / h)
    inst = open_fmu(path, "a")
    inst.init(**SETTINGS.get(name, {}))
    _run(inst, 0, n, h)
    state = inst.fmu.getFMUstate()
    serialized = inst.fmu.serializeFMUstate(state)
    first = _run(inst, n, 2 * n, h)
    inst.fmu.setFMUstate(state)
    again = _run(inst, n, 2 * n, h)
    restored = inst.fmu.deSerializeFMUstate(serialized)
    inst.fmu.setFMUstate(restored)
    third = _run(inst, n, 2 * n, h)
    inst.fmu.freeFMUstate(state)
    inst.fmu.freeFMUstate(restored)
    assert first == again == third
    print(f"\n{name}: {n} steps of {h} s after the restore, {len(inst.outputs)} outputs, identical; "
          f"serialised state {len(serialized)} bytes")


def _attitude_inputs(k: int) -> dict:
    """A thrust demand that moves, and a tilted, turning quadrotor."""
    a = 0.1 * math.sin(0.05 * k)
    R = [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]]
    values = {f"u[{i}]": x for i, x in enumerate((0.5 * math.sin(0.37 * k), 0.3 * math.cos(0.21 * k), HOVER), 1)}
    values.update({f"quad.R[{i},{j}]": R[i - 1][j - 1] for i in (1, 2, 3) for j in (1, 2, 3)})
    values.update({f"quad.Omega[{i}]": 0.2 * math.sin(0.1 * k + i) for i in (1, 2, 3)})
    return values


@pytest.mark.skipif("AttitudeController" not in FMUS, reason="AttitudeController not registered in fmus/registry.py")
def test_four_attitude_controllers_and_a_plant_in_one_process_stay_independent(registered_fmus, open_fmu):
    """Four AttitudeController instances with different gains, stepped interleaved with a Plant,
    give what each gives alone; their outputs differ, so the gains did reach them."""
    gains = [0.3, 0.6, 0.9, 1.2]
    steps, h = 200, 0.001
    plant = open_fmu(registered_fmus / "Plant.fmu", "plant")
    plant.init(**SETTINGS["Plant"])
    group = [open_fmu(registered_fmus / "AttitudeController.fmu", f"att{j}") for j in range(1, 5)]
    for inst, k_R in zip(group, gains):
        inst.init(k_R=k_R, **_attitude_inputs(0))
    together = [[] for _ in group]
    for k in range(steps):
        for inst, rows in zip(group, together):
            inst.set_values(_attitude_inputs(k))
            inst.fmu.doStep(k * h, h)
            rows.append(_outputs(inst))
        plant.fmu.doStep(k * h, h)
    for k_R, rows in zip(gains, together):
        alone = open_fmu(registered_fmus / "AttitudeController.fmu", f"alone_{k_R}")
        alone.init(k_R=k_R, **_attitude_inputs(0))
        solo = []
        for k in range(steps):
            alone.set_values(_attitude_inputs(k))
            alone.fmu.doStep(k * h, h)
            solo.append(_outputs(alone))
        assert rows == solo, f"k_R = {k_R}"
    assert len({tuple(map(tuple, rows)) for rows in together}) == 4
