"""The two elastic formulations agree; stiff cables stay stable and accurate; eps -> 0 approaches the reduced model.

The Cartesian formulation runs as numpy (CartesianIntegrator) and as the Plant's C model
(tests/support/native_oracle.py), against scipy's DOP853 on the coordinates formulation: the C model over 2 s, the
numpy implementations over 0.1 s (2 s with -m slow; tests/components/test_plant_native.py holds the C model to
numpy's Cartesian one at rounding); the eps sweep, long, as the C model only."""
from __future__ import annotations

import numpy as np
import pytest

from components.manifold import orthonormality_error
from components.plant.block import ElasticPlant, ReducedPlant
from components.plant.cartesian import CartesianIntegrator
from components.plant.coordinates import CoordinateIntegrator, prop1_accelerations, reduced_accelerations
from components.plant.params import PlantParams, cable_from_eps
from components.plant.state import to_bodies
from components.interface import vec

from support.formulations import FULL, INPUT_HOLD, SHORT_WINDOW, WINDOWS, case, dop853_states, flat, golden_states
from support.native_oracle import NativePlant, plant_fmu, published_bodies
from support.plant_cases import excited_state, random_inputs, smooth_inputs

# one worker runs all its tests, so its module fixtures are made once
pytestmark = pytest.mark.xdist_group("test_plant_formulations")

H = 1e-3


@pytest.fixture(scope="module")
def formulation_case():
    """(p, s0, the inputs of each interval, the oracle's state at the end of each window): the oracle's
    DOP853 run as tests/golden/formulations_dop853.json holds it (test_the_golden_states_are_dop853s_now
    integrates it again, slow)."""
    p, s0, inputs = case()
    return p, s0, inputs, golden_states()


@pytest.mark.slow
def test_the_golden_states_are_dop853s_now():
    """The file against the oracle run now. The same scipy gives the same bits; another release may differ
    by its rounding, which stays within the oracle's 5e-12 accuracy (both runs within it: 1e-11)."""
    now, stored = dop853_states(), golden_states()
    assert sorted(now) == sorted(stored) == sorted(WINDOWS)
    for k in WINDOWS:
        a, b = flat(now[k]), flat(stored[k])
        assert np.max(np.abs(a - b)) <= 1e-11 * max(1.0, np.max(np.abs(b))), k


IMPLEMENTATIONS = [
    pytest.param("native", FULL, id="native-2s"),
    pytest.param("numpy", SHORT_WINDOW, id="numpy-0.1s"),
    pytest.param("coordinates", SHORT_WINDOW, id="coordinates-0.1s"),
    pytest.param("numpy", FULL, id="numpy-2s", marks=pytest.mark.slow),
    pytest.param("coordinates", FULL, id="coordinates-2s", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("kind, intervals", IMPLEMENTATIONS)
def test_formulations_agree_to_1e9_under_random_inputs(open_fmu, formulation_case, kind, intervals):
    """Both implementations of the Cartesian formulation (RK4 composition, 1e-4 s sub-steps) and the
    coordinates one's RK4 (1e-4 s) against the coordinates ODE integrated by DOP853."""
    p, s0, inputs, states = formulation_case
    if kind == "coordinates":
        it = CoordinateIntegrator(p, reduced=False, max_step=1e-4)
        it.load(s0)
    else:
        it = CartesianIntegrator(p, order=4, max_step=1e-4) if kind == "numpy" else \
            NativePlant(open_fmu, p, order=4, max_step=1e-4)
        it.load(to_bodies(p, s0))
    for u in inputs[:intervals]:
        it.step(u, INPUT_HOLD)
    a = to_bodies(p, it.state()) if kind == "coordinates" else it.bodies()
    b = to_bodies(p, states[intervals])
    for name in ("x_L", "v_L", "R_L", "Omega_L", "x_Q", "v_Q", "R_Q", "Omega_Q"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) <= 1e-9 * max(1.0, np.max(np.abs(y))), (kind, name)


def test_prop1_and_reduced_accelerations_agree_when_cables_are_rigid_in_motion():
    """With l = L and dl = 0, Proposition 1 gives the reduced model's accelerations once the tension
    it is fed equals the reduced model's constraint force."""
    p = PlantParams.paper()
    s = excited_state(p, seed=8)
    s.l[:], s.dl[:] = p.L, 0.0
    s.omega -= np.sum(s.omega * s.q, axis=1)[:, None] * s.q
    u = random_inputs(p, np.random.default_rng(1))
    dv_r, dOm_r, dw_r, T_r = reduced_accelerations(p, s, u)
    # a stiffness that turns the constraint force into a spring stretch of 1e-9 of L
    k = 1e9 / p.L
    s.l = p.L + T_r / k
    dv, dOm, zdd, _ = prop1_accelerations(p.with_(k=k, c=0.0), s, u)
    ddl = np.sum(s.q * zdd, axis=1) + s.l * np.sum(s.omega**2, axis=1)
    assert np.allclose(dv, dv_r, atol=1e-6) and np.allclose(dOm, dOm_r, atol=1e-6)
    assert np.max(np.abs(ddl)) < 1e-5


def drive(block, steps, params):
    block.set("init.load.x[3]", 2.0)
    for k, v in params.items():
        block.set(k, v)
    p = PlantParams.paper()

    def set_inputs(t):
        u = smooth_inputs(p, t)
        for j in range(p.n):
            block.set(f"quad[{j + 1}].f", u.f[j])
            for i in range(3):
                block.set(f"quad[{j + 1}].M[{i + 1}]", u.M[j, i])

    set_inputs(0.0)
    block.initialize(0.0)
    X = []
    for i in range(steps):
        set_inputs(i * H)
        block.step(i * H, H)
        X.append([block.get(n) for n in vec("load.x")])
    return np.array(X), block


EPS = (0.3, 0.1, 0.03, 0.01, 0.003, 0.001)


@pytest.fixture(scope="module")
def eps_runs(open_fmu_module):
    open_fmu = open_fmu_module
    steps = 1000
    # the inelastic model's C model, which tests/fmus/test_native_plant_reduced.py holds to ReducedPlant to rounding
    reduced, _ = drive(plant_fmu(open_fmu, model="PlantReduced"), steps, {})
    runs = {}
    for eps in EPS:
        k, c = cable_from_eps(eps)
        prm = {"cable.k": k, "cable.c": c}
        X, blk = drive(plant_fmu(open_fmu), steps, prm)
        Xf, _ = drive(plant_fmu(open_fmu, name="fine"), steps, {**prm, "integrator.max_step": H / 8})
        runs[eps] = dict(X=X, fine=Xf, bodies=published_bodies(blk.inst.reals, 4))
    return reduced, runs


def test_stiff_cables_stay_stable_and_accurate_at_1ms(eps_runs):
    """eps 0.3 -> 0.001 (k x 9e4): the 1 ms run stays within 10% of its own deviation from the
    reduced model of a run with 8x finer sub-steps, so the eps study measures physics, not error."""
    reduced, runs = eps_runs
    for eps, r in runs.items():
        err = np.max(np.abs(r["X"] - r["fine"]))
        dev = np.max(np.abs(r["fine"] - reduced))
        assert np.all(np.isfinite(r["X"]))
        assert err < 0.1 * dev, (eps, err, dev)
        b = r["bodies"]
        assert orthonormality_error(b.R_L) < 1e-12 and orthonormality_error(b.R_Q) < 1e-12


def test_elastic_approaches_reduced_at_least_linearly_in_eps(eps_runs):
    reduced, runs = eps_runs
    eps = np.array(EPS[1:])
    dev = np.array([np.max(np.abs(runs[e]["fine"] - reduced)) for e in EPS[1:]])
    slope = np.polyfit(np.log(eps), np.log(dev), 1)[0]
    assert np.all(np.diff(dev) < 0)
    # Khalil's theorem 11.2 bounds the deviation by O(eps); started on the slow manifold (l = L up
    # to O(eps^2)) the measured rate is about 2 (see docs/model.md).
    assert slope > 0.9, (slope, dev)


def test_reduced_block_keeps_cables_inelastic_and_tension_balances_weight():
    X, blk = drive(ReducedPlant(), 200, {})
    p = PlantParams.paper()
    T = [blk.get(f"cable[{j}].tension") for j in range(1, 5)]
    assert all(blk.get(f"cable[{j}].l") == p.L for j in range(1, 5))
    # Newton on the load, vertically: the constraint tensions (from the cable equations) and the
    # acceleration (from the coupled solve) are computed apart, so this checks their consistency
    qz = [-blk.get(f"cable[{j}].q[3]") for j in range(1, 5)]
    a_z = blk.get("load.a[3]")
    assert abs(sum(t * c for t, c in zip(T, qz)) - p.m_L * (p.g + a_z)) < 1e-9 * p.m_L * p.g


def test_block_outputs_are_consistent_with_state():
    _, blk = drive(ElasticPlant(), 100, {})
    s = blk.coords()
    for j in range(4):
        q = np.array([blk.get(n) for n in vec(f"cable[{j + 1}].q")])
        assert np.allclose(q, s.q[j], atol=1e-15) and abs(np.linalg.norm(q) - 1) < 1e-14
        assert blk.get(f"cable[{j + 1}].l") == pytest.approx(s.l[j], abs=1e-15)
