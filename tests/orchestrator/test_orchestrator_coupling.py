"""The master's time and coupling semantics on toy FMUs with closed-form answers:
Gauss-Seidel vs Jacobi, multi-rate schedules, when a slower output becomes visible, extrapolation,
integer time."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.util import read_csv

from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS

G, K, H, X0, N = -0.5, 2.0, 0.01, 1.0, 100  # scenarios/toy_loop.toml


def run(path, tmp_path, fmus, *settings, backend="fmu"):
    result = run_scenario(path, tmp_path / "out", list(settings), backend, fmus)
    assert result.status == "ok", result.error
    return read_csv(result.csv), result


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_feedback_loop_follows_the_exact_discrete_recursion(tmp_path, registered_fmus, coupling):
    """integrator -> gain -> integrator. With a = g k h, and y_0 = k x_0 from initialisation:
    Gauss-Seidel (integrator first, the gain sees the new x):  x_{n+1} = (1 + a) x_n, so x_n = (1 + a)^n x_0;
    Jacobi (both see the old values):   x_{n+1} = x_n + a x_{n-1}, x_{-1} = x_0, so
    x_n = A r1^n + B r2^n with r = (1 +- sqrt(1 + 4a)) / 2, fixed by x_0 and x_1 = (1 + a) x_0."""
    res, _ = run(SCENARIOS / "toy_loop.toml", tmp_path, registered_fmus, f"coupling={coupling}")
    a, n = G * K * H, np.arange(N + 1)
    if coupling == "gauss-seidel":
        expected = (1 + a) ** n * X0
    else:
        r1, r2 = (1 + math.sqrt(1 + 4 * a)) / 2, (1 - math.sqrt(1 + 4 * a)) / 2
        B = (X0 * (1 + a) - r1 * X0) / (r2 - r1)
        expected = (X0 - B) * r1 ** n + B * r2 ** n
    np.testing.assert_allclose(res["integrator.x"], expected, rtol=0, atol=1e-12)
    # and the schemes really differ, by far more than the tolerance
    other = "jacobi" if coupling == "gauss-seidel" else "gauss-seidel"
    res2, _ = run(SCENARIOS / "toy_loop.toml", tmp_path / other, registered_fmus, f"coupling={other}")
    assert np.max(np.abs(res2["integrator.x"] - res["integrator.x"])) > 1e-4


STEPS_MS = {"source": 2, "gain": 5, "fast": 1}  # scenarios/toy_multirate.toml, 100 ms


def visible_gain_input(m: int, coupling: str) -> float:
    """What the gain (5 ms) is given at its step at m ms from the source integrator (2 ms, x = t)."""
    if coupling == "jacobi":  # libcosim: transfers at multiples of lcm(2, 5) = 10 ms only
        return 10 * (m // 10) / 1000
    return (2 * (m // 2) + 2) / 1000  # Gauss-Seidel: the source stepped first, its output is for the step's end


def visible_fast_input(m: int, coupling: str) -> float:
    """What the fast integrator (1 ms) is given at m ms from the gain (5 ms, y = 3 u)."""
    if coupling == "jacobi":  # the output of the gain's step that ended at the latest multiple of 5 ms <= m
        last = 5 * (m // 5) - 5
        return 3 * visible_gain_input(last, coupling) if last >= 0 else 0.0
    return 3 * visible_gain_input(5 * (m // 5), coupling)  # the gain's latest step, even if it ends later


@pytest.mark.parametrize("coupling", ["jacobi", "gauss-seidel"])
def test_multirate_steps_at_each_instances_rate_and_sees_what_the_rule_says(
        tmp_path, registered_fmus, fmi_calls, coupling):
    res, result = run(SCENARIOS / "toy_multirate.toml", tmp_path, registered_fmus, f"coupling={coupling}",
                      "record.variables=['*.x', '*.u', 'gain.y']")
    for name, ms in STEPS_MS.items():
        calls = [(t, h) for inst, t, h in fmi_calls.steps if inst == name]
        assert len(calls) == 100 // ms == result.summary["metrics"]["instances"][name]["steps"]
        assert all(h == ms / 1000 and t == k * ms * 10**6 / 10**9 for k, (t, h) in enumerate(calls))
    ms = np.arange(101)
    expected_gain_u = [visible_gain_input(5 * (m // 5), coupling) for m in ms[:-1]]
    # recorded inputs are those of the instance's latest step (held over it)
    np.testing.assert_allclose(res["gain.u"][1:], expected_gain_u, rtol=0, atol=1e-12)
    u_fast = np.array([visible_fast_input(m, coupling) for m in ms[:-1]])
    np.testing.assert_allclose(res["fast.u"][1:], u_fast, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["fast.x"], np.concatenate([[0.0], np.cumsum(u_fast * 1e-3)]), rtol=0, atol=1e-12)
    # a record between two of an instance's communication points shows the earlier one
    np.testing.assert_allclose(res["source.x"], 2 * (ms // 2) / 1000, rtol=0, atol=1e-12)


@pytest.mark.parametrize("coupling, exact_from", [("jacobi", 5), ("gauss-seidel", 0)])
def test_linear_extrapolation_of_a_slower_source_recovers_a_ramp(tmp_path, registered_fmus, scenario_file,
                                                                 coupling, exact_from):
    """A 5 ms integrator of u = 1 outputs x = t; a 1 ms reader extrapolating its last two samples
    sees t itself once it has two: the initial value is the first. Jacobi gets the second at 5 ms
    (and holds x(0) = 0 before); Gauss-Seidel at 0 ms already, as the source steps first."""
    path = scenario_file(f"""
        stop_time = 0.05
        coupling = "{coupling}"
        extrapolation = "linear"
        [instances.slow]
        model = "ToyIntegrator"
        step = 0.005
        inputs = {{ u = 1.0 }}
        [instances.reader]
        model = "ToyIntegrator"
        step = 0.001
        [connections]
        "reader.u" = "slow.x"
        [record]
        variables = ["reader.u"]
        """)
    res, _ = run(path, tmp_path, registered_fmus)
    m = np.arange(50)
    expected = np.where(m >= exact_from, m / 1000, 0.0)
    np.testing.assert_allclose(res["reader.u"][1:], expected, rtol=0, atol=1e-15)


def test_integer_ticks_end_exactly_at_the_stop_time(tmp_path, scenario_file):
    """40 s at 0.5 ms: 80000 steps, each at t = k * 0.0005 to the nearest double, ending at 40.0."""
    path = scenario_file("""
        stop_time = 40.0
        step = 0.0005
        [instances.clock]
        model = "ToyFaulty"
        parameters = { fail_time = 1e9 }
        [record]
        variables = ["clock.time"]
        interval = 0.5
        """)
    res, result = run(path, tmp_path, None, backend="direct")
    m = result.summary["metrics"]
    assert m["final_time"] == 40.0 and m["instances"]["clock"]["steps"] == 80000 and m["base_steps"] == 80000
    assert res["time"][-1] == 40.0 and len(res) == 81
    # ToyFaulty reports t + h of its last step: the step at k = 79999 started at 39.9995 exactly as parsed
    assert res["clock.time"][-1] == 79999 * 500000 / 1e9 + 0.0005
    assert list(res["time"]) == [k * 500000000 / 1e9 for k in range(81)]


def test_a_third_coupling_scheme_is_one_object(tmp_path, monkeypatch):
    """A scheme the C loop does not know (stepper None) runs in Python: here Jacobi's rule under
    another name, which must give Jacobi's bytes."""
    from orchestrator.coupling import SCHEMES
    from orchestrator.coupling.jacobi import Jacobi

    class PythonJacobi(Jacobi):
        name, stepper = "jacobi-in-python", None
    monkeypatch.setitem(SCHEMES, PythonJacobi.name, PythonJacobi())
    runs = [run_scenario(SCENARIOS / "multirate_default.toml", tmp_path / c, ["stop_time=0.2", f"coupling={c}"], "direct")
            for c in ("jacobi", PythonJacobi.name)]
    assert [r.status for r in runs] == ["ok", "ok"]
    assert runs[0].csv.read_bytes() == runs[1].csv.read_bytes()
