"""The paper's gains as the continuous-time loop they are for (components/control/paper_gains.py):
the C loop is the numpy IdealLoop to rounding, its 40 s give the MSE the issue measured, and with
the thrusts held over each step the same loop diverges."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from components.control.ideal import IdealLoop
from components.control.load import LoadGains, LoadLaw, LoadState
from components.control.paper_gains import CONTINUOUS_MSE, PAPER_MSE, PAPER_START, run_loop
from components.control.reference import Trajectory
from components.manifold import E3
from components.plant.params import PlantParams

from support.build import ROOT

H = 2e-3
MEASURED = (0.028, 0.037, 0.079)        # the figures for this loop


def numpy_loop(steps: int, hold: bool) -> np.ndarray:
    """e_x of ideal.IdealLoop (numpy) from the paper's start, at each step."""
    p = PlantParams.paper()
    loop = IdealLoop(LoadLaw(p, LoadGains()), Trajectory(), hold=hold)
    s = LoadState(np.array(PAPER_START), np.zeros(3), np.eye(3), np.zeros(3), np.tile(-E3, (p.n, 1)),
                  np.zeros((p.n, 3)))
    e_x = [loop.control(s, 0.0)["e_x"]]
    for k in range(steps):
        s = loop.step(s, k * H, H)
        e_x.append(loop.control(s, (k + 1) * H)["e_x"])
    return np.array(e_x)


def test_the_c_loop_is_the_numpy_ideal_loop_to_rounding():
    """Over 0.1 s from the 3.4 m initial error (the 599/s mode settling, e_x moving by cm): the two
    differ by rounding only, 7e-15 m measured against errors of 2.5 m; 1e-12 m leaves a margin of
    100 for other compilers' and BLAS's sums, while a wrong stage time or a held thrust would show
    at the 1e-4 m level within a step."""
    c = run_loop(stop=0.1, step=H)
    assert c.error is None and c.e_x.shape == (51, 3)
    reference = numpy_loop(50, hold=False)
    assert np.max(np.abs(c.e_x - reference)) <= 1e-12
    assert np.max(np.abs(reference[-1] - reference[0])) > 1e-3          # not a still state


def test_the_held_loop_is_the_numpy_one_until_both_diverge():
    """u held over the 2 ms step: the C loop stops at the step from t = 0.012 s; numpy's follows the
    same path (to rounding while the numbers are small) and fails with a singular system there too."""
    c = run_loop(stop=0.1, step=H, sampled=True)
    assert c.error == ("the closed loop diverged in the step from t = 0.012 s: the load's attitude can no longer "
                       "be brought back onto SO(3)")
    with np.errstate(all="ignore"), pytest.raises(np.linalg.LinAlgError):
        numpy_loop(50, hold=True)
    first = numpy_loop(4, hold=True)
    assert np.max(np.abs(c.e_x[:5] - first)) <= 1e-12 * np.max(np.abs(first))


def test_the_paper_gains_mse_over_40_s_is_the_measured_one():
    """The paper's trajectory from its start, 40 s in 2 ms RK4 steps with the law in every stage:
    within 5 % of the issue's (0.028, 0.037, 0.079), the figures the module states for it, and below
    the paper's own (0.036, 0.051, 0.086) on every axis."""
    run = run_loop()
    assert run.error is None and run.times[-1] == pytest.approx(40.0)
    assert np.allclose(run.mse, MEASURED, rtol=0.05, atol=0), run.mse
    assert np.allclose(run.mse, CONTINUOUS_MSE, rtol=1e-3, atol=0), run.mse
    assert np.all(run.mse < PAPER_MSE)
    assert np.max(np.abs(run.e_x[-500:])) < 1e-5           # converged: the last second tracks to 10 um


def test_the_command_prints_the_table_and_a_divergence_exits_1():
    def command(*args):
        return subprocess.run([sys.executable, "-m", "components.control.paper_gains", *args], cwd=ROOT,
                              capture_output=True, text=True, timeout=120)
    ok = command("--stop", "1")
    assert ok.returncode == 0 and ok.stdout.splitlines()[1].split()[:2] == ["axis", "MSE"]
    assert [line.split()[0] for line in ok.stdout.splitlines()[2:]] == ["x", "y", "z"]
    held = command("--sampled", "--stop", "1", "--step", "0.001")
    assert held.returncode == 1 and "stopped: the closed loop diverged in the step from t = 0.116 s" in held.stdout
