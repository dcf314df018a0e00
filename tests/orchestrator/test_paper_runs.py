"""The paper's Section VII runs, full length (40 s each, a few seconds of wall time each).

Nominal: the MSE per axis must be within a factor 1.5 of the paper's (0.036, 0.051, 0.086).
Disturbed: the MSE is reported beside the paper's (0.0398, 0.0804, 0.1048), not matched; what
Theorem 2 claims is checked instead: after the transient the error stays bounded and does not grow.
Same physics: paper_nominal and multirate_default through the native FMUs and on the direct backend
write the same bytes.
"""
from __future__ import annotations

import pytest
from fmpy.util import read_csv

from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS

# one worker runs all its tests, so its module fixtures are made once
pytestmark = pytest.mark.xdist_group("test_paper_runs")


@pytest.fixture(scope="module")
def runs(tmp_path_factory, registered_fmus):
    out = tmp_path_factory.mktemp("paper")
    return {name: run_scenario(SCENARIOS / f"{name}.toml", out / name, (), "fmu", registered_fmus)
            for name in ("paper_nominal", "paper_disturbed")}


def test_nominal_mse_within_a_factor_1_5_of_the_paper(runs):
    r = runs["paper_nominal"]
    assert r.status == "ok", r.error
    for s in r.summary["scores"]["signals"]:
        assert 1 / 1.5 <= s["ratio"] <= 1.5, s
        assert abs(s["final"]) < 1e-4       # converged onto the trajectory by 40 s


def test_disturbed_error_is_ultimately_bounded(runs):
    import numpy as np
    from fmpy.util import read_csv
    r = runs["paper_disturbed"]
    assert r.status == "ok", r.error
    res = read_csv(r.csv)
    t = res["time"]
    for k in (1, 2, 3):
        e = np.abs(res[f"ctrl.ctrl.e_x[{k}]"])
        early, late = e[(t >= 10) & (t < 20)].max(), e[t >= 30].max()
        assert late <= 1.2 * early + 1e-3          # no growth after the transient
        assert late < 0.02 * 3.4                   # below 2 % of the 3.4 m initial error


@pytest.mark.parametrize("name", ["paper_nominal", "paper_disturbed", "multirate_default"])
def test_native_fmus_and_the_direct_backend_write_the_same_bytes_over_40_s(tmp_path, registered_fmus, runs, name):
    """Both run the same C models (the direct backend the build cache's binaries, in this process)."""
    fmu = runs[name].csv if name in runs else run_scenario(SCENARIOS / f"{name}.toml", tmp_path / "fmu", (), "fmu",
                                                           registered_fmus).csv
    direct = run_scenario(SCENARIOS / f"{name}.toml", tmp_path / "direct", (), "direct", registered_fmus)
    assert direct.status == "ok", direct.error
    assert read_csv(fmu)["time"][-1] == 40.0
    assert direct.csv.read_bytes() == fmu.read_bytes()
