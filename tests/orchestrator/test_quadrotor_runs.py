"""paper_nominal and multirate_default for 3, 6 and 8 quadrotors (`--set quadrotors=N`), 40 s each:
they complete and track (max |e_x| over the last 20 s below 1 cm, on every axis), and the fmu and
direct backends write the same bytes (both run the same C models, the direct one in process).

Default suite: paper_nominal for 3 and 8 and multirate_default for 6 through the FMUs, and one
of them (paper_nominal, 3) on the direct backend too. Marked slow: the other three pairs, and
the direct runs of the rest.
"""
from __future__ import annotations

import numpy as np
import pytest
from fmpy.util import read_csv

from fmus.registry import QUADROTOR_MODELS, model_name
from orchestrator.run import run_scenario

from support.build import build_fmus
from support.scenarios import SCENARIOS

TRACKED_AFTER = 20.0      # s: the last 20 s of the 40
TOLERANCE = 0.01          # m
RUNS = [(name, n) for name in ("paper_nominal", "multirate_default") for n in (3, 6, 8)]


def cases(fast: set) -> list:
    return [pytest.param(name, n, marks=() if (name, n) in fast else pytest.mark.slow, id=f"{name}-{n}")
            for name, n in RUNS]


@pytest.fixture(scope="module")
def fmus(registered_fmus):
    """The session's FMU folder with the per-N models of 3, 6 and 8 quadrotors built into it."""
    needed = [model_name(base, n) for n in (3, 6, 8) for base in QUADROTOR_MODELS]
    missing = [m for m in needed if not (registered_fmus / f"{m}.fmu").is_file()]
    if missing:
        build_fmus(registered_fmus, missing)
    return registered_fmus


@pytest.fixture(scope="module")
def run(fmus, tmp_path_factory):
    """run(name, n, backend) -> its RunResult, each run once per module."""
    done = {}
    out = tmp_path_factory.mktemp("quadrotor_runs")

    def get(name: str, n: int, backend: str):
        key = (name, n, backend)
        if key not in done:
            done[key] = run_scenario(SCENARIOS / f"{name}.toml", out / f"{name}_{n}_{backend}", [f"quadrotors={n}"],
                                     backend, fmus)
        return done[key]
    return get


@pytest.mark.parametrize("name, n", cases({("paper_nominal", 3), ("paper_nominal", 8), ("multirate_default", 6)}))
def test_completes_40_s_and_tracks_within_1_cm(run, name, n):
    r = run(name, n, "fmu")
    assert r.status == "ok", r.error
    res = read_csv(r.csv)
    assert res["time"][-1] == 40.0
    assert [f"plant.cable[{j}].tension" in res.dtype.names for j in (n, n + 1)] == [True, False]
    late = res["time"] >= TRACKED_AFTER
    worst = max(float(np.max(np.abs(res[f"ctrl.ctrl.e_x[{k}]"][late]))) for k in (1, 2, 3))
    print(f"\n{name}, {n} quadrotors: max |e_x| over the last 20 s = {worst:.3g} m")
    assert worst < TOLERANCE
    assert r.summary["metrics"]["instances"]["plant"]["model"] == model_name("Plant", n)
    assert [k for k in r.summary["metrics"]["instances"] if k.startswith("att")] == [f"att{j}" for j in range(1, n + 1)]


@pytest.mark.parametrize("name, n", cases({("paper_nominal", 3)}))
def test_fmu_and_direct_backends_write_the_same_bytes(run, name, n):
    fmu, direct = run(name, n, "fmu"), run(name, n, "direct")
    assert fmu.status == direct.status == "ok", (fmu.error, direct.error)
    assert direct.csv.read_bytes() == fmu.csv.read_bytes()


def test_an_attachment_point_moved_in_the_plant_and_the_controller_still_tracks(tmp_path):
    """attach[2].r overridden, for the plant and the load controller's allocation alike (each has its
    own copy of the layout: the scenario sets both)."""
    moved = [0.3, 1.5, 0.1]
    sets = ["quadrotors=6", "stop_time=10", f"plant.attach[2].r={moved}", f"ctrl.attach[2].r={moved}"]
    r = run_scenario(SCENARIOS / "multirate_default.toml", tmp_path, sets, "direct")
    assert r.status == "ok", r.error
    assert [r.summary["start_values"][i][f"attach[2].r[{k}]"] for i in ("plant", "ctrl") for k in (1, 2, 3)] == moved * 2
    res = read_csv(r.csv)
    late = res["time"] >= 5.0
    assert max(float(np.max(np.abs(res[f"ctrl.ctrl.e_x[{k}]"][late]))) for k in (1, 2, 3)) < TOLERANCE
