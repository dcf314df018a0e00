"""The python flavour (``python -m fmus.build --flavour python``: pythonfmu around the Python blocks),
kept as the way to change the physics in Python and still export it: every registered FMU builds,
FMPy's validation finds nothing, and a short paper run through these FMUs, the numpy blocks, is the
native FMUs' run to rounding. Its `kernel` starts at "numpy", and "native" is refused naming the
native flavour.

The rest of the suite runs native FMUs; these few tests are the python flavour's own.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv

from fmus.registry import FMUS
from orchestrator.run import run_scenario

from support.build import ROOT
from support.scenarios import SCENARIOS
from support.validation import validate

# one worker runs all its tests, so its module fixtures are made once
pytestmark = pytest.mark.xdist_group("test_fmu_python_flavour")

# a short paper run: 250 steps of 2 ms, every step recorded
PAPER = ("paper_nominal", ["stop_time=0.5", "record.interval=0.002"])
PAPER_MODELS = ("Reference", "Plant", "LoadController", "AttitudeController")
TOLERANCE = 1e-12  # of each column's scale, max(1, max |blocks|)

# one worker builds its share of the FMUs with fmus.build.build_one; a failure is reported by name
_WORKER = """
import sys
from pathlib import Path
from fmus.build import build_one
for name in sys.argv[2:]:
    try:
        build_one(name, Path(sys.argv[1]), flavour="python")
    except Exception as e:
        print(f"{name}: build failed: {type(e).__name__}: {e}", file=sys.stderr)
"""


@pytest.fixture(scope="module")
def python_fmus(tmp_path_factory):
    """Model name -> its python-flavour FMU, or why there is none. Built in subprocesses (the test
    process never imports a build's temporary bundle), in parallel."""
    out = tmp_path_factory.mktemp("python_flavour")
    names = list(FMUS)
    workers = max(2, min(len(names), os.cpu_count() or 1))
    procs = [subprocess.Popen([sys.executable, "-c", _WORKER, str(out), *names[k::workers]], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for k in range(workers)]
    said = "".join(p.communicate(timeout=600)[1] for p in procs)
    return {n: out / f"{n}.fmu" if (out / f"{n}.fmu").is_file() else
            ("\n".join(x for x in said.splitlines() if x.startswith(f"{n}:")) or said or "no FMU written")
            for n in names}


def built(fmus: dict, name: str):
    fmu = fmus[name]
    if isinstance(fmu, str):
        pytest.fail(f"{name}: no python-flavour FMU: {fmu}", pytrace=False)
    return fmu


@pytest.mark.parametrize("name", FMUS)
def test_every_registered_fmu_builds_and_validates(python_fmus, name):
    fmu = built(python_fmus, name)
    assert validate(fmu) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == name and md.coSimulation.needsExecutionTool is True


ORACLE = [f"{i}.kernel=numpy" for i in ("ref", "plant", "ctrl", "att*")]   # every instance as its Python block


def test_short_paper_run_equals_the_blocks_run(python_fmus, registered_fmus, tmp_path):
    """The python flavour's run is the direct backend's on the numpy blocks (what these FMUs contain);
    the warnings (cables in compression) are the native FMUs' too, worded the same by the Python
    blocks and the C models. registered_fmus: the session's native FMUs."""
    scenario = SCENARIOS / f"{PAPER[0]}.toml"
    runs = {"python": run_scenario(scenario, tmp_path / "python", PAPER[1], "fmu",
                                   [built(python_fmus, n) for n in PAPER_MODELS][0].parent),
            "blocks": run_scenario(scenario, tmp_path / "blocks", PAPER[1] + ORACLE, "direct"),
            "native": run_scenario(scenario, tmp_path / "native", PAPER[1], "fmu", registered_fmus)}
    for flavour, r in runs.items():
        assert r.status == "ok", f"{flavour}: {r.error}"
    a, b = (read_csv(runs[f].csv) for f in ("python", "blocks"))
    assert a.dtype.names == b.dtype.names and len(b) == 251
    np.testing.assert_array_equal(a["time"], b["time"])
    off = {n: float(np.abs(a[n] - b[n]).max() / max(1.0, np.abs(b[n]).max())) for n in b.dtype.names}
    assert all(np.isfinite(a[n]).all() for n in a.dtype.names)
    worst = max(off, key=off.get)
    assert off[worst] <= TOLERANCE, f"{worst}: python flavour off the blocks' run by {off[worst]:.3g} of its scale"
    assert runs["python"].summary["warnings"] == runs["blocks"].summary["warnings"] == runs["native"].summary["warnings"]


NATIVE_REFUSED = ('parameter \'kernel\': a python-flavour FMU computes with its Python block only; for kernel = '
                  '"native" build the native flavour (python -m fmus.build --flavour native)')


def test_kernel_numpy_runs_in_the_python_flavour(python_fmus, registered_fmus, open_fmu):
    """What the native FMUs' refusal of kernel = "numpy" points to: here it is the start value and
    runs, and agrees with the native FMU's C model to rounding; "native" is refused, naming the
    flavour that has it."""
    fmu = built(python_fmus, "Plant")
    assert open_fmu(fmu, "start").vars["kernel"].start == "numpy"
    outputs = {}
    for flavour, path in (("python", fmu), ("native", registered_fmus / "Plant.fmu")):
        f = open_fmu(path, flavour)
        f.init()
        for k in range(20):
            f.fmu.doStep(k * 0.001, 0.001)
        outputs[flavour] = np.array(f.reals(f.outputs))
    a, b = outputs["python"], outputs["native"]
    assert np.isfinite(b).all() and np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max())
    f = open_fmu(fmu, "refused")
    f.fmu.setupExperiment(startTime=0.0)
    f.set(kernel="native")
    f.fmu.enterInitializationMode()
    with pytest.raises(Exception):
        f.fmu.exitInitializationMode()
    assert f"Plant.exit_initialization_mode failed: ParameterError: {NATIVE_REFUSED}" in [m for _, m in f.messages]
