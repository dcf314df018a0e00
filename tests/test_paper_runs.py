"""The paper's Section VII runs, full length (40 s each, about a minute of wall time each).

Nominal: the MSE per axis must be within a factor 1.5 of the paper's (0.036, 0.051, 0.086).
Disturbed: the MSE is reported beside the paper's (0.0398, 0.0804, 0.1048), not matched; what
Theorem 2 claims is checked instead: after the transient the error stays bounded and does not grow.
"""
from __future__ import annotations

import pytest

from orchestrator.run import run_scenario
from orchestrator_fixtures import SCENARIOS, registered_fmus  # noqa: F401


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
