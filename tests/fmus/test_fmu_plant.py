"""Plant.fmu and PlantReduced.fmu against the blocks stepped directly: same numbers, same roll-back."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus import registry

from support.build import PLANTS
from support.validation import validate

H, STEPS = 1e-3, 200


def inputs_at(iface, k: int) -> dict[str, float]:
    """Hover thrust (m_Q + m_L/n) g per quadrotor plus small sinusoids, and small moments."""
    f = [v.name for v in iface.of("input") if v.name.endswith(".f")]
    hover = (iface["m_Q"].start + iface["m_L"].start / len(f)) * iface["g"].start
    t = k * H
    u = {name: hover * (1 + 0.05 * math.sin(2 * math.pi * 5 * t + j)) for j, name in enumerate(f)}
    for j in range(1, len(f) + 1):
        for i in range(1, 4):
            u[f"quad[{j}].M[{i}]"] = 1e-3 * math.sin(2 * math.pi * 2 * t + i + j)
    return u


def run_block(block, k0: int, n: int) -> list[list[float]]:
    outs = [v.name for v in block.interface.of("output")]
    rows = []
    for k in range(k0, k0 + n):
        for name, x in inputs_at(block.interface, k).items():
            block.set(name, x)
        block.step(k * H, H)
        rows.append([block.get(o) for o in outs])
    return rows


def run_fmu(inst, iface, k0: int, n: int) -> list[list[float]]:
    outs = [v.name for v in iface.of("output")]
    rows = []
    for k in range(k0, k0 + n):
        inst.set_values(inputs_at(iface, k))
        inst.fmu.doStep(k * H, H)
        rows.append(inst.reals(outs))
    return rows


def start(inst, block):
    """Both initialised with the inputs of step 0 (the plant publishes accelerations at start)."""
    u = inputs_at(block.interface, 0)
    for name, x in u.items():
        block.set(name, x)
    block.initialize(0.0)
    inst.set_values(u)
    inst.init()


@pytest.mark.parametrize("name", PLANTS)
def test_fmpy_validate_finds_no_problem(plant_fmus, name):
    assert validate(plant_fmus[name]) == []


@pytest.mark.parametrize("name", ["PlantReduced"])
def test_fmu_reproduces_the_block(plant_fmus, open_fmu, name):
    """Plant's C model differs from its numpy block by the stiff cable's magnified rounding: held to
    the bound derived for it in tests/fmus/test_native_plant.py (test_outputs_equal_the_blocks_to_rounding)."""
    block = registry.make_block(name)  # ImportError here while components/plant/block.py is missing
    inst = open_fmu(plant_fmus[name])
    start(inst, block)
    outs = [v.name for v in block.interface.of("output")]
    np.testing.assert_allclose(inst.reals(outs), [block.get(o) for o in outs], rtol=1e-12, atol=1e-12)
    got, ref = np.array(run_fmu(inst, block.interface, 0, STEPS)), np.array(run_block(block, 0, STEPS))
    assert np.all(np.isfinite(ref)) and np.ptp(ref[:, outs.index("load.x[3]")]) > 0  # it did move
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", PLANTS)
def test_serialized_state_roll_back_is_exact(plant_fmus, open_fmu, name):
    block = registry.make_block(name)
    inst = open_fmu(plant_fmus[name])
    start(inst, block)
    run_fmu(inst, block.interface, 0, 20)
    state = inst.fmu.getFMUstate()
    blob = inst.fmu.serializeFMUstate(state)
    inst.fmu.freeFMUstate(state)
    first = run_fmu(inst, block.interface, 20, 20)
    restored = inst.fmu.deSerializeFMUstate(blob)
    inst.fmu.setFMUstate(restored)
    inst.fmu.freeFMUstate(restored)
    assert run_fmu(inst, block.interface, 20, 20) == first


def test_two_plant_instances_in_one_process_stay_independent(plant_fmus, open_fmu):
    """Different masses, interleaved steps: each gives the bits of an instance run alone."""
    iface = registry.make_block("Plant").interface
    alone = {}
    for m_L in (3.0, 1.0):
        inst = open_fmu(plant_fmus["Plant"], f"alone{m_L}")
        inst.set(m_L=m_L)
        start(inst, registry.make_block("Plant"))
        alone[m_L] = run_fmu(inst, iface, 0, 50)
    pair = {m_L: open_fmu(plant_fmus["Plant"], f"pair{m_L}") for m_L in alone}
    for m_L, inst in pair.items():
        inst.set(m_L=m_L)
        start(inst, registry.make_block("Plant"))
    rows = {m_L: [] for m_L in pair}
    for k in range(50):
        for m_L, inst in pair.items():
            rows[m_L] += run_fmu(inst, iface, k, 1)
    assert rows == alone and alone[3.0] != alone[1.0]


def test_variable_docs_are_generated_from_the_interfaces():
    from pathlib import Path

    from fmus.docs import document
    from fmus.registry import FMUS

    doc = Path(__file__).resolve().parents[2] / "docs" / "variables.md"
    assert doc.read_text() == document(FMUS), "docs/variables.md is stale: run python -m fmus.docs --out docs/variables.md"


def test_plant_initialised_after_the_bundles_folder_is_gone(plant_fmus, tmp_path):
    """FMUs built from one source share one bundle in a process, imported from the folder the host
    extracted the first of them to; fmpy deletes that folder after its run. A Plant initialised
    later (here after a PlantReduced run, which never needs the compiled kernel) must still find
    its kernel: it is loaded when the bundle is imported. In a fresh process, so that the bundle is
    imported by PlantReduced first."""
    import os
    import subprocess
    import sys

    script = ("import sys\nfrom fmpy import simulate_fmu\n"
              "simulate_fmu(sys.argv[1], stop_time=0.01, step_size=1e-3)\n"
              "r = simulate_fmu(sys.argv[2], stop_time=0.01, step_size=1e-3)\n"
              "print(r['load.x[3]'][-1])\n")
    r = subprocess.run([sys.executable, "-c", script, str(plant_fmus["PlantReduced"]), str(plant_fmus["Plant"])],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120,
                       env={**os.environ, "QUADLOAD_NATIVE_CACHE": str(tmp_path / "cache")})  # no cache to fall back on
    assert r.returncode == 0, r.stderr[-2000:]
    assert float(r.stdout.split()[-1]) < 0     # it fell (no thrust): the plant did step
