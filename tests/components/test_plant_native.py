"""The Plant's C model (components/native/models/plant.c around the kernel components/native/plant.c,
its cached native FMU run in this process) against the numpy reference (block.py, cartesian.py).

Tolerance, from where the two differ: they evaluate the same formulas, but in other summation
orders (numpy's BLAS may also fuse multiply-adds, and its sin/cos may differ from libm's by an ulp),
so each operation's result differs by a few units of its last place, EPS = 2^-52. The stiff cable
magnifies one of them: the cable length l is a difference of positions of size X (the largest
coordinate of a body), so it carries an absolute error ~ X EPS, and the tension k (l - L) one of
k X EPS, a relative error KAPPA EPS with KAPPA = k X / T_max (T_max the largest tension of the run,
at least the hover tension); the accelerations, and through them velocities, rates and angular
rates, inherit it. So one step may differ by C EPS (1 + KAPPA) of each output family's scale
(the family: all load.a[i], all cable[j].tension, ...), and N steps, while the dynamics do not
amplify errors exponentially, by at most N + 1 times that (errors add, at most linearly).
C = 16: the measured maximum of deviation / (EPS (1 + KAPPA) (N + 1)) over these cases is 14.7
(first step), 0.28 (100 steps) and 0.21 (300 steps, two starts). Undamped slack cables are the exception: their snapping taut
amplifies any rounding exponentially (e-folding in ~20 ms at eps = 0.001), so there the kernels are
held to the reference's own sensitivity instead (test_undamped_slack_cables_diverge_no_faster_than_rounding_does).
"""
from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from components.errors import NumericalError, ParameterError
from components.plant.block import ElasticPlant, ReducedPlant
from components.plant.cartesian import CartesianIntegrator
from components.plant.params import PlantParams
from components.plant.state import Inputs, to_bodies

from support.native_oracle import Fmu, NativePlant, plant_fmu, set_initial_state, set_inputs
from support.plant_cases import excited_state, random_inputs, smooth_inputs
from support.plant import C, families, params_of, plant_params, rounding_unit, worst
from support.undamped import H, UNDAMPED_GOLDEN, UNDAMPED_SEEDS, flat_bodies, undamped_case, undamped_runs


def make(b, prm, state=None, u0=None):
    """The block (or the C model, an Fmu) b with these parameters, initial state and inputs, initialised."""
    b.set("init.load.x[3]", 2.0)
    for k, v in prm.items():
        b.set(k, v)
    if state is not None:
        set_initial_state(b, state)
    if u0 is not None:
        set_inputs(b, u0)
    b.initialize(0.0)
    return b


def outputs(block) -> list[float]:
    if isinstance(block, Fmu):
        return block.row()
    return [block.get(v.name) for v in block.interface.of("output")]


def run_pair(open_fmu, prm, state, inputs, steps, h=H, n=4):
    """The numpy block and the C model from the same state under the same inputs: outputs per step
    (row 0: after initialisation), and the two."""
    u = inputs(0)
    a, b = make(ElasticPlant(n), prm, state, u), make(plant_fmu(open_fmu, n), prm, state, u)
    A, B = [outputs(a)], [outputs(b)]
    for i in range(steps):
        for blk in (a, b):
            set_inputs(blk, u)
            blk.step(i * h, h)
        A.append(outputs(a))
        B.append(outputs(b))
        u = inputs(i + 1)
    return np.array(A), np.array(B), a, b


def deviation(A, B, block, p) -> tuple[float, str]:
    """The largest |native - numpy| over each output family's scale, in units of EPS (1 + KAPPA)."""
    return worst({name: (A[:, i], B[:, i]) for name, i in families(block).items()}, rounding_unit(A, block, p))


CASES = [
    dict(eps=0.1, order=4), dict(eps=0.1, order=2), dict(eps=0.1, damped=False),
    dict(eps=0.01), dict(eps=0.01, order=4), dict(eps=0.01, damped=False, order=4),
    dict(eps=0.01, tension_only=True, order=4), dict(eps=0.01, max_step=2.5e-4),
    dict(eps=0.001), dict(eps=0.001, damped=False, order=2), dict(eps=0.001, tension_only=True),
    dict(eps=0.01, tilted=True, order=4), dict(eps=0.001, tilted=True), dict(eps=0.01, n=3), dict(eps=0.01, n=6, tilted=True),
]


def label(case) -> str:
    return ",".join(f"{k}={v}" for k, v in case.items())


def random_case_inputs(p, seed):
    rng = np.random.default_rng(seed)
    return lambda i: random_inputs(p, rng)


def case_runs(open_fmu, case, seeds, steps):
    """run_pair from each seed's random state under random inputs: (seed, A, B, a, b, p)."""
    prm, n = params_of(case), case.get("n", 4)
    p = plant_params(prm, n)
    for seed in seeds:
        s = excited_state(p, seed=seed, stretch=1e-3 if case["eps"] < 0.1 else 0.01)
        yield (seed, *run_pair(open_fmu, prm, s, random_case_inputs(p, seed), steps, n=n), p)


@pytest.mark.parametrize("case", CASES, ids=label)
def test_first_step_from_random_states_matches_numpy(open_fmu, case):
    """Initialisation (publish alone) and one step, from 8 random swinging, spinning, stretched states."""
    for seed, A, B, a, b, p in case_runs(open_fmu, case, range(8), 1):
        d, name = deviation(A, B, a, p)
        assert d <= C * 2, (seed, name, d)     # N + 1 = 2
        if not case.get("tilted"):   # the attitudes do not feel the cables, and V_Q = I: the same operations
            np.testing.assert_array_equal(A[:, families(a)["quad.R"]], B[:, families(a)["quad.R"]])


# the numpy reference on a short window by default: 100 steps from one random start per case (the
# first-step test above holds 8 starts per case); 300 steps from two starts with -m slow
WINDOWS = [pytest.param(100, (0,), id="100-steps"), pytest.param(300, (0, 1), id="300-steps", marks=pytest.mark.slow)]


@pytest.mark.parametrize("steps, seeds", WINDOWS)
@pytest.mark.parametrize("case", CASES, ids=label)
def test_many_steps_match_numpy(open_fmu, case, steps, seeds):
    for seed, A, B, a, b, p in case_runs(open_fmu, case, seeds, steps):
        d, name = deviation(A, B, a, p)
        assert d <= C * (steps + 1), (seed, name, d)


def test_slack_cables_with_dampers_re_solve_like_numpy(open_fmu):
    """Tension-only cables, stretched 2 cm, no thrust: the cables go slack and snap taut, and a damper
    that would push makes the implicit kick solve again without that cable (188 times in 300 steps
    of the numpy run); numpy's and the kernel's choices must be the same."""
    prm = {"cable.k": 1e3, "cable.c": 20.0, "cable.tension_only": True, "integrator.max_step": 2.5e-4}
    p = plant_params(prm)
    s = excited_state(p, seed=11, stretch=0.02)
    A, B, a, b = run_pair(open_fmu, prm, s, lambda i: Inputs.zero(p.n), 300)
    fam = families(a)
    assert (A[:, fam["cable.l"]] < p.L).any() and (A[:, fam["cable.tension"]] == 0).any()   # slack seen
    d, name = deviation(A, B, a, p)
    assert d <= C * 301, (name, d)
    np.testing.assert_array_equal(A[:, fam["cable.tension"]] == 0, B[:, fam["cable.tension"]] == 0)


def native_undamped_run(open_fmu, seed):
    p, s, inputs = undamped_case(seed)
    nat = NativePlant(open_fmu, p)
    nat.load(s)
    for u in inputs:
        nat.step(u, H)
    return flat_bodies(nat)


def golden_undamped() -> dict[int, tuple[np.ndarray, np.ndarray]]:
    runs = json.loads(UNDAMPED_GOLDEN.read_text())
    return {int(seed): (np.array(r["reference"]), np.array(r["moved"])) for seed, r in runs.items()}


def assert_within_rounding_sensitivity(seed, ref, moved, nat):
    d_self, d_nat = np.abs(moved - ref).max(), np.abs(nat - ref).max()
    assert d_self > 1e-8                    # chaos indeed: 4 ulp have grown by > 1e7
    assert d_nat <= 10 * d_self, (seed, d_nat, d_self)
    return d_self


def test_undamped_slack_cables_diverge_no_faster_than_rounding_does(open_fmu):
    """Undamped stiff slack cables (eps = 0.001, c = 0) snap taut and amplify any rounding
    exponentially. The C model is held to the reference's own sensitivity: the numpy run from the
    start state with every component moved by 4 ulp. Measured over seeds 0-5, 300 steps:
    |native - numpy| / |numpy' - numpy| <= 2.4 (0.6 s; the gap reaches 1e-2 m by then).
    The reference's two runs are the golden file's."""
    golden = golden_undamped()
    assert sorted(golden) == list(UNDAMPED_SEEDS)
    for seed, (ref, moved) in golden.items():
        assert_within_rounding_sensitivity(seed, ref, moved, native_undamped_run(open_fmu, seed))


@pytest.mark.slow
def test_numpy_reproduces_the_undamped_slack_golden_runs(open_fmu):
    """The reference run now, and the C model held to it as above; the golden reference is one more
    realisation of the same rounding, so it is held to the live run by the same bound (it is the
    live run, bit for bit, where numpy rounds as where the file was written)."""
    for seed, (golden_ref, _) in golden_undamped().items():
        ref, moved, nat = undamped_runs(seed, lambda p: NativePlant(open_fmu, p))
        d_self = assert_within_rounding_sensitivity(seed, ref, moved, nat)
        assert np.abs(golden_ref - ref).max() <= 10 * d_self, seed


@pytest.mark.parametrize("order", [2, 4])
def test_integrator_and_c_model_agree_directly_and_native_keeps_momentum(open_fmu, order):
    """CartesianIntegrator alone (no block) and the C model: the same bodies after 200 steps, and the
    C model's step conserves linear and angular momentum to round-off as the numpy one does."""
    from components.plant import mechanics as mech
    p = PlantParams.paper(g=0.0)
    s = to_bodies(p, excited_state(p, seed=3))
    a, b = CartesianIntegrator(p, order=order), NativePlant(open_fmu, p, order=order)
    a.load(s)
    b.load(s)
    P0, H0 = mech.linear_momentum(p, b.bodies()), mech.angular_momentum(p, b.bodies())
    for _ in range(200):
        a.step(Inputs.zero(p.n), H)
        b.step(Inputs.zero(p.n), H)
    x, y = flat_bodies(a), flat_bodies(b)
    assert np.abs(x - y).max() <= 1e-12 * np.abs(x).max()
    assert np.linalg.norm(mech.linear_momentum(p, b.bodies()) - P0) < 1e-10 * np.linalg.norm(P0)
    assert np.linalg.norm(mech.angular_momentum(p, b.bodies()) - H0) < 1e-10 * np.linalg.norm(H0)


# -- errors of the block (the C model's are the block's strings: tests/fmus/test_native_plant.py) -----

def numpy_block(prm=None):
    return make(ElasticPlant(), prm or {})


def error_of(block, t, h=1e-3):
    with pytest.raises(Exception) as e:
        block.step(t, h)
    return type(e.value), str(e.value)


@pytest.mark.parametrize("name, value", [("quad[2].f", math.nan), ("dist.M[3]", -math.inf), ("quad[1].M[2]", "x"),
                                         ("quad[3].f", None)])
def test_bad_input_is_a_numerical_error_and_leaves_the_state(name, value):
    b = numpy_block()
    before = b.integrator.state.copy()
    b.set(name, value)
    assert error_of(b, 0.0)[0] is NumericalError
    np.testing.assert_array_equal(b.integrator.state, before)


def test_non_finite_state_is_a_numerical_error():
    b = numpy_block()
    b.integrator.Pi[0, 1] = math.nan
    kind, text = error_of(b, 0.0)
    assert kind is NumericalError and "state became non-finite" in text


# -- state: roll-back, copies ---------------------------------------------------------------------

def drive(block, k0, steps, p=PlantParams.paper()):
    rows = []
    for k in range(k0, k0 + steps):
        set_inputs(block, smooth_inputs(p, k * H))
        block.step(k * H, H)
        rows.append(outputs(block))
    return rows


def test_get_state_set_state_round_trip_is_exact():
    b = numpy_block()
    drive(b, 0, 20)
    state = json.loads(json.dumps(b.get_state()))   # as an FMU serialises it
    first = drive(b, 20, 20)
    b.set_state(state)
    assert drive(b, 20, 20) == first
    fresh = ElasticPlant()                          # restoring into an instance never initialised
    fresh.set_state(copy.deepcopy(state))
    assert drive(fresh, 20, 20) == first


def test_a_copied_plant_steps_apart_from_the_original():
    """The FMU adapter deep-copies blocks: the copy's views must be its own."""
    import pickle
    b = numpy_block()
    drive(b, 0, 10)
    twin, thawed = copy.deepcopy(b), pickle.loads(pickle.dumps(b.integrator))
    assert np.shares_memory(twin.integrator.R, twin.integrator.state)
    assert not np.shares_memory(twin.integrator.state, b.integrator.state)
    np.testing.assert_array_equal(thawed.state, b.integrator.state)
    ahead = drive(twin, 10, 10)
    assert b.integrator.hidden() != twin.integrator.hidden()        # the original did not move
    assert drive(b, 10, 10) == ahead


# -- the parameter --------------------------------------------------------------------------------

def test_kernel_parameter_is_checked_and_the_blocks_compute_with_numpy_whatever_it_says():
    b = ElasticPlant()
    b.set("kernel", "fortran")
    with pytest.raises(ParameterError, match="kernel"):
        make(b, {})
    for kernel in ("native", "numpy"):   # the hosts' choice: the block is numpy whatever it says
        r = ReducedPlant()
        r.set("kernel", kernel)
        r.initialize(0.0)


def test_coordinates_formulation_ignores_the_kernel():
    runs = []
    for kernel in ("native", "numpy"):
        b = ElasticPlant(formulation="coordinates")
        b.set("kernel", kernel)
        b.set("init.load.x[3]", 2.0)
        b.set("cable.k", 1e3)
        b.initialize(0.0)
        runs.append(drive(b, 0, 5))
    assert runs[0] == runs[1]


# -- closed loop ------------------------------------------------------------------------------------

def test_paper_nominal_closed_loop_matches_numpy(tmp_path):
    """scenarios/paper_nominal.toml, direct backend, 2 s (1000 steps of 2 ms), plant kernel native
    against numpy. Measured: the load positions differ by at most 6.4e-15 m. Bound 1e-12 m: one
    rounding of |x| <= 5 m (EPS 5 m ~ 1e-15 m) added in each of the 1000 steps, as if the loop
    damped none of them (it does: the cables are damped and the controller is stable)."""
    from fmpy.util import read_csv

    from orchestrator.run import run_scenario
    from support.scenarios import SCENARIOS
    res = {}
    for kernel in ("numpy", "native"):
        r = run_scenario(SCENARIOS / "paper_nominal.toml", tmp_path / kernel, ["stop_time=2", f"plant.kernel={kernel}"],
                         "direct")
        assert r.status == "ok", r.error
        res[kernel] = read_csv(r.csv)
    cols = [f"plant.load.x[{i}]" for i in (1, 2, 3)]
    diff = max(np.abs(res["numpy"][c] - res["native"][c]).max() for c in cols)
    assert res["numpy"]["time"][-1] == pytest.approx(2.0)
    assert 0 < diff <= 1e-12, diff       # > 0: the two runs did use different kernels
