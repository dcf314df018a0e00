"""`quadload run --backend libcosim`: libcosim's C++ master runs the exported scenario and writes the
same results folder; within 1e-9 of our Jacobi master; what it cannot run is refused, named."""
from __future__ import annotations

import pytest
from fmpy.util import read_csv

from orchestrator.errors import ScenarioError
from orchestrator.run import run_scenario
from orchestrator.results import csv_column
from orchestrator.run import check_scenario

from support.scenarios import SCENARIOS
from support.export import differences

TOL = 1e-9        # what the export's libcosim comparison holds (tests/export/test_export_libcosim.py)
JACOBI_3S = ["stop_time=3", "coupling=jacobi"]


def names(structure) -> list[str]:
    return [f"{inst}.{var}" for inst, var in structure.record]


def test_multirate_default_in_libcosim_matches_our_jacobi_run(tmp_path, registered_fmus):
    path = SCENARIOS / "multirate_default.toml"
    theirs = run_scenario(path, tmp_path / "libcosim", JACOBI_3S, "libcosim", registered_fmus)
    ours = run_scenario(path, tmp_path / "ours", JACOBI_3S, "fmu", registered_fmus)
    assert theirs.status == ours.status == "ok", (theirs.error, ours.error)
    a, b = read_csv(theirs.csv), read_csv(ours.csv)
    assert a.dtype.names == b.dtype.names and b["time"][-1] == 3.0
    # inputs from the first step on: at t0 libcosim's initialisation differs by construction (docs/export.md)
    structure = check_scenario(path, JACOBI_3S, "fmu", registered_fmus)
    d = differences({"time": a["time"], **{n: a[csv_column(n)] for n in names(structure)}},
                    {"time": b["time"], **{n: b[csv_column(n)] for n in names(structure)}}, structure)
    assert max(d.values()) < TOL, max(d.items(), key=lambda kv: kv[1])
    assert theirs.summary["backend"] == "libcosim" and theirs.summary["scores"].keys() == ours.summary["scores"].keys()


@pytest.mark.parametrize("assignments, key, says", [
    (["stop_time=0.1"], "coupling", "Jacobi"),                                          # the file says gauss-seidel
    (["stop_time=0.1", "coupling=jacobi", "extrapolation=linear"], "extrapolation", "holds inputs"),
])
def test_what_libcosim_cannot_run_is_refused_before_anything_runs(tmp_path, registered_fmus, assignments, key, says):
    with pytest.raises(ScenarioError) as e:
        run_scenario(SCENARIOS / "multirate_default.toml", tmp_path / "out", assignments, "libcosim", registered_fmus)
    assert e.value.key == key and says in str(e.value)
    assert not (tmp_path / "out").exists()
