"""The LoadController's C model (load_controller.c around load_law.c, run as its native FMU in this
process: native_oracle.NativeBlock) against the block, the numpy law, the reference.

Tolerance: RTOL = 1e-12 of each output group's scale (its largest |value| under numpy; a group that
is zero under numpy must be zero under C). Why: the two evaluate the same formulas, but numpy's
matrix and Cauchy products (taylor.py sums all coefficient pairs in one matrix product) add in an
order C cannot copy, so they differ by rounding: each output is a few hundred flops deep, which
bounds the difference near 500 eps ~ 5e-14 of the terms it is made of. Measured with this file's
random_inputs over 150 seeds for each case of the first test (1800 states and references: n = 3,
4, 6; both accel sources; both gain sets): 2.2e-14 at most (dw_d), 1.3e-14 for u, <= 3e-15 for
the others, 0 for e_x, e_v, F.
1e-12 leaves a margin of 45 over the worst measured.
The groups' scales hide no ill-conditioning here: the random cables carry forces of newtons, and
q_d's derivatives divide by |mu~_j|; a cable asked for a force near MU_MIN is tested for the exact
idle rule instead.
"""
from __future__ import annotations

import numpy as np
import pytest

from components.control.load import MU_MIN
from components.control.load_block import OUTPUTS, LoadController, _names
from components.errors import NumericalError
from components.interface import mat, vec
from components.manifold import E3, MANIFOLD_TOL, expm_so3, manifold_problem, normalize, orthonormality_error
from fmus.registry import model_name

from support.native_oracle import NativeBlock
from support.load_law import RTOL, SCENARIO_GAINS, random_inputs


def controllers(open_fmu, n: int = 4) -> list:
    """The C model and the block, not initialised."""
    return [NativeBlock(open_fmu, model_name("LoadController", n)), LoadController(n)]


def pair(open_fmu, n: int = 4, **params) -> list:
    """The C model and the block, initialised (on the start values; their warning drained)."""
    out = controllers(open_fmu, n)
    for c in out:
        for k, v in params.items():
            c.set(k, v)
        c.initialize(0.0)
        c.drain_warnings()
    return out


def apply(ctrls, inputs: dict) -> None:
    for c in ctrls:
        for k, v in inputs.items():
            c.set(k, v)
        c.evaluate()


def group(c: LoadController, name: str) -> np.ndarray:
    shape = next(shape for g, shape, _, _ in OUTPUTS if g == name)
    return np.array([c.values[k] for k in _names(name, shape, c.n)])


def assert_agree(native: LoadController, numpy: LoadController) -> None:
    for name, _, _, _ in OUTPUTS:
        x, y = group(native, name), group(numpy, name)
        scale = np.max(np.abs(y))
        assert np.max(np.abs(x - y)) <= RTOL * scale, (name, np.max(np.abs(x - y)), scale)


# -- the law -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [3, 4, 6])
@pytest.mark.parametrize("accel_source", ["model", "measured"])
@pytest.mark.parametrize("gains", [{}, SCENARIO_GAINS], ids=["default-gains", "scenario-gains"])
def test_native_equals_numpy_on_random_states(open_fmu, n, accel_source, gains):
    ctrls = pair(open_fmu, n, accel_source=accel_source, **gains)
    for seed in range(40):
        inputs = random_inputs(np.random.default_rng(1000 * n + seed), n)
        apply(ctrls, inputs)
        assert_agree(*ctrls)
    if accel_source == "measured":    # the plant's signals are used, not the model's
        assert group(ctrls[0], "a").tolist() == [inputs[k] for k in vec("load.a")]


def test_cables_asked_for_no_force_keep_their_direction_in_both(open_fmu):
    """A free-fall reference with zero errors asks every cable for mu~ = 0 (test_control_load's case)."""
    ctrls = pair(open_fmu)
    d = random_inputs(np.random.default_rng(7), 4)       # swinging cables, a measured acceleration
    d.update(zip(vec("ref.x"), [d[k] for k in vec("load.x")]))
    d.update(zip(mat("ref.R") + mat("load.R"), np.eye(3).ravel().tolist() * 2))
    d.update({k: 0.0 for k in vec("ref.v") + vec("load.v") + vec("ref.Omega") + vec("load.Omega")})
    d.update({k: 0.0 for r in ("j", "s", "dOmega", "ddOmega", "dddOmega") for k in vec(f"ref.{r}")})
    d.update(zip(vec("ref.a"), (-9.81 * E3).tolist()))
    apply(ctrls, d)
    for c in ctrls:
        assert not np.any(group(c, "mu_d")) and not np.any(group(c, "w_d")) and not np.any(group(c, "dw_d"))
    assert_agree(*ctrls)


@pytest.mark.parametrize("n, j", [(3, 0), (4, 2), (6, 5)])
def test_one_idle_cable_takes_the_idle_rule_in_both(open_fmu, n, j):
    """A reference whose F~, M~ lie in the null space of cable j's rows of P_pinv: mu~_j = 0 to rounding
    (< MU_MIN), the other cables pulling. Cable j keeps its direction with zero desired rates, though
    mu~_j's derivatives are not zero: the idle rule, not the formula, gives them."""
    ctrls = pair(open_fmu, n)
    native, numpy = ctrls
    d = random_inputs(np.random.default_rng(50 + n), n)
    d.update({k: 0.0 for k in vec("ref.a") + vec("ref.dOmega")})
    apply([numpy], d)
    law, R = numpy._law, np.array([d[k] for k in mat("load.R")]).reshape(3, 3)
    Rd = np.array([d[k] for k in mat("ref.R")]).reshape(3, 3)
    F0, M0 = group(numpy, "F"), group(numpy, "M")          # F~, M~ with dv_d = 0, dOmega_d = 0
    w0 = np.concatenate([R.T @ F0, M0])
    null = np.linalg.svd(law.P_pinv[3 * j:3 * j + 3])[2][3:].T   # cable j's rows vanish on it
    w = null @ (null.T @ w0)
    d.update(zip(vec("ref.a"), ((R @ w[:3] - F0) / law.p.m_L).tolist()))          # F~ = F0 + m_L dv_d
    d.update(zip(vec("ref.dOmega"), (Rd.T @ R @ law.J_inv @ (w[3:] - M0)).tolist()))  # M~ = M0 + J R^T R_d dOmega_d
    apply(ctrls, d)
    q = np.array([d[k] for k in vec(f"cable[{j + 1}].q")])
    for c in ctrls:
        mu_d = group(c, "mu_d").reshape(n, 3)
        assert np.linalg.norm(mu_d[j]) < MU_MIN < np.min(np.delete(np.linalg.norm(mu_d, axis=1), j))
        assert np.allclose(group(c, "q_d").reshape(n, 3)[j], q, rtol=0, atol=1e-15)
        for rates in ("w_d", "dw_d"):
            assert not np.any(group(c, rates).reshape(n, 3)[j])
    assert_agree(*ctrls)


# -- the checks and their messages -----------------------------------------------------------------------
def started(open_fmu, stepped: bool, seed: int = 3) -> list:
    """The C model and the block on the same valid inputs, initialised on them, and stepped once if
    `stepped` (a random state is no start: the start check is off)."""
    ctrls = controllers(open_fmu)
    for c in ctrls:
        c.set("start_check", "off")
        for k, v in random_inputs(np.random.default_rng(seed), 4).items():
            c.set(k, v)
        c.initialize(0.0)
        if stepped:
            c.step(0.0, 1e-3)
        assert c.drain_warnings() == []
    return ctrls


def outcome(c: LoadController, inputs: dict, t: float):
    """What a step with these inputs gives: the exception (type, message), or the outputs, and the warnings."""
    for k, v in inputs.items():
        c.set(k, v)
    try:
        c.step(t, 1e-3)
    except Exception as e:  # noqa: BLE001 - the kernels must fail alike, whatever the failure
        return (type(e), str(e)), c.drain_warnings()
    return {name: group(c, name) for name, _, _, _ in OUTPUTS}, c.drain_warnings()


@pytest.mark.parametrize("stepped", [False, True])
@pytest.mark.parametrize("name, value", [("load.v[2]", float("nan")), ("cable[3].omega[1]", float("inf")),
                                         ("ref.dddOmega[3]", -float("inf")), ("load.R[2,2]", float("nan"))])
def test_a_nan_or_inf_input_is_named_alike(open_fmu, stepped, name, value):
    results = [outcome(c, {name: value}, 1e-3 * stepped) for c in started(open_fmu, stepped)]
    assert results[0] == results[1]
    assert results[0][0] == (NumericalError, f"LoadController: input {name} is {value}")


@pytest.mark.parametrize("inputs, message", [
    (dict(zip(vec("cable[2].q"), [0.0, 0.0, -1.01])), "cable[2].q is not a unit vector (norm 1.01)"),
    ({"load.R[1,2]": 0.01}, "load.R is not a rotation"),
    ({"ref.R[3,3]": 0.0}, "ref.R is not a rotation"),
    ({"ref.R[3,3]": 0.0, **dict(zip(mat("load.R"), np.diag([-1.0, 1.0, 1.0]).ravel()))},   # a reflection, first
     "load.R is not a rotation (max |R^T R - I| = 0, det = -1)"),
    ({"cable[4].q[1]": 0.0, "cable[4].q[2]": 0.0, "cable[4].q[3]": 0.0}, "cable[4].q is not a unit vector (norm 0)"),
])
def test_an_input_off_its_manifold_is_the_rest_command_then_an_error_alike(open_fmu, inputs, message):
    first = [outcome(c, inputs, 0.0) for c in started(open_fmu, stepped=False)]     # the first step: the rest command
    assert first[0][0].keys() == first[1][0].keys()
    assert all(np.array_equal(first[0][0][k], first[1][0][k]) for k in first[0][0])   # both numpy's rest command
    assert first[0][1] == first[1][1] and len(first[0][1]) == 1 and message in first[0][1][0]
    later = [outcome(c, inputs, 1e-3) for c in started(open_fmu, stepped=True)]
    assert later[0] == later[1]
    assert later[0][0][0] is NumericalError and later[0][0][1].startswith(f"LoadController: {message}")


def near_limit_cable(side: float) -> list[float]:
    """A cable direction whose norm is 1 + MANIFOLD_TOL + side (|side| < 1e-12: load.c leaves it to numpy)."""
    q = normalize(np.array([0.3, -0.2, -1.0])) * (1.0 + MANIFOLD_TOL + side)
    assert abs(abs(np.linalg.norm(q) - 1.0) - MANIFOLD_TOL) < 1e-12
    return q.tolist()


def near_limit_rotation(side: float) -> list[float]:
    """A load attitude with max |R^T R - I| = MANIFOLD_TOL + side, to rounding."""
    R = expm_so3(np.array([0.1, 0.2, -0.3])) * np.sqrt(1.0 + MANIFOLD_TOL + side)
    assert abs(orthonormality_error(R) - MANIFOLD_TOL) < 1e-12
    return R.ravel().tolist()


@pytest.mark.parametrize("side", [-5e-13, 5e-13])
@pytest.mark.parametrize("which", ["cable", "rotation"])
def test_inputs_at_the_manifold_tolerance_are_judged_alike(open_fmu, side, which):
    """Within load_law.c's margin of MANIFOLD_TOL, manifold.py's rule decides for the C model too: both
    accept (and agree to RTOL) or both refuse, with numpy's message."""
    if which == "cable":
        inputs, name, kind = dict(zip(vec("cable[1].q"), near_limit_cable(side))), "cable[1].q", "S2"
    else:
        inputs, name, kind = dict(zip(mat("load.R"), near_limit_rotation(side))), "load.R", "R"
    value = np.array(list(inputs.values()))
    expected = manifold_problem(name, value, kind)
    results = [outcome(c, inputs, 1e-3) for c in started(open_fmu, stepped=True)]
    if expected is None:
        for name_, _, _, _ in OUTPUTS:
            scale = np.max(np.abs(results[1][0][name_]))
            assert np.max(np.abs(results[0][0][name_] - results[1][0][name_])) <= RTOL * scale
    else:
        assert results[0] == results[1] == ((NumericalError, f"LoadController: {expected}"), [])
    assert (expected is None) == (side < 0)


@pytest.mark.parametrize("value", [3, np.float32(0.25), "0.5", "abc"])
def test_inputs_that_are_not_floats_are_read_alike(open_fmu, value):
    """An int, a numpy scalar, a numeric string (numpy converts it), a string that is none."""
    results = [outcome(c, {"load.v[1]": value}, 1e-3) for c in started(open_fmu, stepped=True)]
    if isinstance(results[1][0], dict):
        for name, _, _, _ in OUTPUTS:
            scale = np.max(np.abs(results[1][0][name]))
            assert np.max(np.abs(results[0][0][name] - results[1][0][name])) <= RTOL * scale
    else:
        assert results[0] == results[1]
    if value == "abc":
        assert results[0][0][0] is ValueError


def test_an_input_of_none_is_named_as_it_was_set():
    """None (NaN to numpy; no FMU takes it): the block's NumericalError names the value as set."""
    c = LoadController()
    c.set("start_check", "off")
    c.initialize(0.0)
    assert outcome(c, {"load.v[1]": None}, 0.0)[0] == (NumericalError, "LoadController: input load.v[1] is None")


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_outputs_that_overflow_are_named_alike(open_fmu):
    results = [outcome(c, {"load.x[1]": 1e150}, 1e-3) for c in started(open_fmu, stepped=True)]
    assert results[0] == results[1] == ((NumericalError, "LoadController: ctrl.u is not finite"), [])


def test_kernel_parameter_is_the_backends_choice():
    """The block is the numpy implementation whatever `kernel` says (the C model refuses a bad one:
    tests/fmus/test_native_load_controller.py)."""
    assert LoadController().interface["kernel"].start == "native"
    c = LoadController()
    c.set("kernel", "fortran")
    c.initialize(0.0)
    assert c.get("ctrl.u[1,3]") > 0


# -- closed loop -----------------------------------------------------------------------------------------
def test_paper_nominal_closed_loop_is_the_same_with_either_kernel(tmp_path):
    """paper_nominal, direct backend, 2 s (1000 steps of 2 ms): the load's path with kernel = native against
    kernel = numpy. Measured: max |x_native - x_numpy| = 2.7e-15 m (u differs by 4e-11 N at most, of
    |u| ~ 50 N). Bound: 1e-9 m. Why: a per-step thrust difference of at most ~1e-10 N (RTOL of |u|
    with its initial transient of a few hundred N) acting on the ~5 kg system for 2 s moves the load by
    at most 1e-10 / 5 * 2^2 / 2 ~ 4e-11 m if nothing amplified it; the loop is stable (the scenario
    converges) and 1e-9 m leaves a factor 25 for its transient gains. A wrong kernel is off by far more:
    the reference moves 1 m/s."""
    from fmpy.util import read_csv

    from orchestrator.run import run_scenario
    from support.scenarios import SCENARIOS

    runs = {}
    for kernel in ("native", "numpy"):
        r = run_scenario(SCENARIOS / "paper_nominal.toml", tmp_path / kernel,
                         ["stop_time=2", "record.interval=0.002", f"ctrl.kernel={kernel}"], "direct")
        assert r.status == "ok", r.error
        runs[kernel] = read_csv(r.csv)
    a, b = runs["native"], runs["numpy"]
    assert a["time"][-1] == pytest.approx(2.0) and len(a) == len(b) == 1001
    x = [f"plant.load.x[{i}]" for i in (1, 2, 3)]
    assert max(np.max(np.abs(a[k] - b[k])) for k in x) <= 1e-9


# -- in an FMU -------------------------------------------------------------------------------------------
SECOND_FMU_OF_A_BUNDLE = """
import os, sys
from fmpy import simulate_fmu
for path in sys.argv[1:]:      # each extracted to a temporary folder, deleted after its run
    r = simulate_fmu(path, stop_time=0.005, output_interval=0.001)
    assert len(r) == 6, path
print("ok", flush=True)
os._exit(0)   # no interpreter teardown: pythonfmu's rare abort there (test_fmu_adapter, docs/reliability.md)
"""


def test_the_load_controller_fmu_runs_after_another_fmu_of_its_bundle(controller_fmus):
    """fmpy deletes an FMU's extraction folder after its run: the next FMU of the same build still runs,
    needing no file of the first. A fresh process, so that no earlier test has loaded either."""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-c", SECOND_FMU_OF_A_BUNDLE, str(controller_fmus["AttitudeController"]),
                        str(controller_fmus["LoadController"])], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]
