"""The controller-side FMUs alone in FMPy: valid, with units, and equal to their blocks to 1e-12."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description

from fmus import registry

from support.build import CONTROLLERS, build_fmus
from support.validation import validate

H, STEPS = 2e-3, 150


def signal_history():
    """Outputs of a Reference and of a plant hovering under slowly varying thrust: realistic inputs."""
    ref, plant = registry.make_block("Reference"), registry.make_block("Plant")
    ref.set("trajectory", "paper")
    plant.set("init.load.x[3]", 2.0)
    ref.initialize(0.0)
    plant.initialize(0.0)
    hover = (0.755 + 2.0 / 4) * 9.81
    rows = []
    for k in range(STEPS):
        for j in range(1, 5):
            plant.set(f"quad[{j}].f", hover * (1 + 0.05 * math.sin(3 * k * H + j)))
            plant.set(f"quad[{j}].M[1]", 1e-3 * math.sin(2 * k * H + j))
        rows.append({**ref.values, **plant.values})
        ref.step(k * H, H)
        plant.step(k * H, H)
    return rows


def inputs_of(iface, row, k):
    out = {}
    for v in iface.of("input"):
        if v.name in row:
            out[v.name] = row[v.name]
        elif v.name.startswith("u["):            # the attitude controller's thrust demand
            i = int(v.name[2]) - 1
            out[v.name] = [0.8 * math.sin(0.5 * k * H), -0.5, 12.0 + math.cos(k * H)][i]
        elif v.name.startswith("quad."):         # ... and its quadrotor: quadrotor 1 of the plant
            out[v.name] = row[v.name.replace("quad.", "quad[1].")]
    return out


@pytest.mark.parametrize("name", CONTROLLERS)
def test_fmpy_validate_finds_no_problem_and_units_are_declared(controller_fmus, name):
    assert validate(controller_fmus[name]) == []
    md = read_model_description(str(controller_fmus[name]))
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert md.unitDefinitions and all(v.declaredType is not None or v.unit is not None for v in reals
                                      if registry.make_block(name).interface[v.name].unit)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_fmu_alone_in_fmpy_reproduces_the_block(controller_fmus, open_fmu, name):
    block = registry.make_block(name)
    inst = open_fmu(controller_fmus[name])
    if name == "Reference":
        block.set("trajectory", "paper")
        inst.set(trajectory="paper")
    if name == "Disturbance":
        block.set("profile", "paper")
        inst.set(profile="paper")
    history = signal_history()
    u0 = inputs_of(block.interface, history[0], 0)
    for n, x in u0.items():
        block.set(n, x)
    inst.set_values(u0)
    block.initialize(0.0)
    inst.init()
    outs = [v.name for v in block.interface.of("output") if v.type == "Real"]
    got, ref = [], []
    for k, row in enumerate(history):
        u = inputs_of(block.interface, row, k)
        for n, x in u.items():
            block.set(n, x)
        inst.set_values(u)
        ref.append([block.get(o) for o in outs])       # same-instant outputs (feedthrough)
        got.append(inst.reals(outs))
        block.step(k * H, H)
        inst.fmu.doStep(k * H, H)
    ref, got = np.array(ref), np.array(got)
    assert np.all(np.isfinite(ref)) and np.max(np.ptp(ref, axis=0)) > 0      # it did something
    if name == "LoadController":     # the block is the numpy law: test_native_load_controller's bound on group scales
        from support.load_law import RTOL
        from support.load_controller import worst
        assert max(worst(dict(zip(outs, g)), dict(zip(outs, r))) for g, r in zip(got, ref)) <= RTOL
    else:
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def test_python_flavour_needs_no_file_after_loading(tmp_path):
    """The python flavour: FMPy's simulate_fmu deletes its extraction folder after each run while
    Python keeps the FMU's modules: a second run must not look for the deleted files. Its `kernel` is
    "numpy" (the blocks are all it contains); "native" is refused. In a fresh process, so that no
    earlier test has loaded the modules."""
    import os
    import subprocess
    import sys
    import textwrap

    python_fmus = build_fmus(tmp_path, ("Reference", "AttitudeController"), flavour="python")
    script = textwrap.dedent(f"""
        import os
        from fmpy import simulate_fmu
        for name in ("Reference", "AttitudeController"):
            path = {str(python_fmus["Reference"].parent)!r} + "/" + name + ".fmu"
            for kernel in ("numpy", "numpy", "native"):
                try:
                    simulate_fmu(path, stop_time=0.01, output_interval=0.002, start_values={{"kernel": kernel}})
                    print(name, kernel, flush=True)
                except Exception:
                    print(name, kernel, "refused", flush=True)
        os._exit(0)   # skip interpreter teardown: pythonfmu's known abort there (test_fmu_adapter.py)
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300,
                       env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.split() == ["Reference", "numpy", "Reference", "numpy", "Reference", "native", "refused",
                                "AttitudeController", "numpy", "AttitudeController", "numpy",
                                "AttitudeController", "native", "refused"]
