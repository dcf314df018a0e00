"""The compiled kernels in the loop: scenarios/paper_nominal, direct backend, 2 s, with the attitude
controllers (att1-att4) or the reference (ref) on the numpy kernel, against everything native.

The kernels differ from numpy by rounding (a few units of the last place per step:
test_control_attitude_native.py, test_reference.py), and the loop is stable, so the load's path
differs at rounding level. Measured max load-position difference: 4.7e-15 m (attitude), 3.6e-15 m
(reference). Bound 1e-12 m, over 200 times the measured, while a real change is seen far above it
(measured: att1's eps changed by 1 part in 1e9 moves the load by 1.1e-10 m, a filter of tau_d = 1 ns
on att1 by 9.3e-9 m, a reference yaw of 1e-9 rad by 5.4e-11 m).
"""
from __future__ import annotations

import numpy as np
import pytest
from fmpy.util import read_csv

from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS

BOUND = 1e-12   # m


def run(folder, *settings):
    return run_scenario(SCENARIOS / "paper_nominal.toml", folder, ("stop_time=2", *settings), "direct")


def load_x(result) -> np.ndarray:
    assert result.status == "ok", result.error
    res = read_csv(result.csv)
    return np.array([res[f"plant.load.x[{i}]"] for i in (1, 2, 3)])


@pytest.fixture(scope="module")
def all_native(tmp_path_factory):
    return load_x(run(tmp_path_factory.mktemp("native")))


@pytest.mark.parametrize("instances", ["att*", "ref"])
def test_numpy_kernel_in_the_loop_gives_the_same_load_path(instances, all_native, tmp_path):
    bad = run(tmp_path / "bad", f"{instances}.kernel=fortran")
    assert bad.status == "failed" and "kernel" in bad.error      # the setting reaches the instances
    ref = load_x(run(tmp_path / "numpy", f"{instances}.kernel=numpy"))
    assert all_native.shape == ref.shape == (3, 201)
    assert np.max(np.abs(all_native - ref)) <= BOUND
