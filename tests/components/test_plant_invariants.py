"""Energy, momentum and work-energy of the elastic plant in both formulations, and of the reduced model.

The Cartesian formulation's long runs are the C model's (tests/support/native_oracle.py NativePlant), which
tests/components/test_plant_native.py holds to the numpy reference to rounding."""
from __future__ import annotations

import numpy as np
import pytest

from components.plant import mechanics as mech
from components.plant.cartesian import CartesianIntegrator
from components.plant.coordinates import CoordinateIntegrator
from components.plant.params import PlantParams
from components.plant.state import Inputs, to_bodies, to_coords

from support.native_oracle import NativePlant
from support.plant_cases import excited_state, smooth_inputs

H = 1e-3
# the reference and the C model; tests/components/test_plant_native.py holds them to rounding at orders 2 and 4,
# so the reference's own runs of the convergence test are slow
KERNELS = (pytest.param("numpy", marks=pytest.mark.slow), "native")


@pytest.fixture
def cartesian(open_fmu):
    """cartesian(kernel, p, order=0, max_step=1e-3): CartesianIntegrator, or the C model driven alike."""
    def make(kernel, p, order=0, max_step=1e-3):
        return CartesianIntegrator(p, order=order, max_step=max_step) if kernel == "numpy" else \
            NativePlant(open_fmu, p, order=order, max_step=max_step)
    return make


def energy(p, b):
    return mech.kinetic_energy(p, b) + mech.potential_energy(p, b)


def cartesian_energy_drift(it, p, T):
    """max |E(t) - E(0)| / |E(0)| over [0, T] with zero inputs."""
    it.load(to_bodies(p, excited_state(p)))
    u = Inputs.zero(p.n)
    E0 = energy(p, it.bodies())
    worst = 0.0
    for _ in range(int(round(T / H))):
        it.step(u, H)
        worst = max(worst, abs(energy(p, it.bodies()) - E0))
    return worst / abs(E0), it.order


@pytest.mark.parametrize("k, bound", [(1e3, 1e-8), (PlantParams().k, 1e-6)])
def test_energy_conserved_without_damping(cartesian, k, bound):
    p = PlantParams.paper(k=k, c=0.0)
    drift, order = cartesian_energy_drift(cartesian("native", p), p, 5.0)
    assert order == 4  # c = 0: the automatic choice is the fourth-order composition
    assert drift < bound


@pytest.mark.parametrize("kernel", KERNELS)
def test_energy_error_falls_at_the_integrators_order(cartesian, kernel):
    p = PlantParams.paper(k=1e3, c=0.0)
    for order in (2, 4):
        e1, _ = cartesian_energy_drift(cartesian(kernel, p, order, 1e-3), p, 1.0)
        e2, _ = cartesian_energy_drift(cartesian(kernel, p, order, 5e-4), p, 1.0)
        observed = np.log2(e1 / e2)
        assert order - 0.5 < observed < order + 1.5, (order, e1, e2, observed)


def test_cartesian_momentum_conserved_to_round_off(cartesian):
    p = PlantParams.paper(g=0.0)        # default, damped cables
    it = cartesian("native", p)
    it.load(to_bodies(p, excited_state(p, seed=3)))
    P0, H0 = mech.linear_momentum(p, it.bodies()), mech.angular_momentum(p, it.bodies())
    u = Inputs.zero(p.n)
    for _ in range(1000):
        it.step(u, H)
    b = it.bodies()
    assert np.linalg.norm(mech.linear_momentum(p, b) - P0) < 1e-10 * np.linalg.norm(P0)
    assert np.linalg.norm(mech.angular_momentum(p, b) - H0) < 1e-10 * np.linalg.norm(H0)


def test_coordinates_momentum_within_1e8_falling_at_rk4_order():
    """The coordinates formulation (numpy only: the independent one) over 0.1 s. Its momentum error is made
    in the first tens of ms and stays: measured 4.401e-9 and 2.602e-10 (order 4.08) after 100 steps, the
    same to four digits after 250."""
    p = PlantParams.paper(g=0.0)
    s0 = excited_state(p, seed=3)
    b0 = to_bodies(p, s0)
    P0, H0 = mech.linear_momentum(p, b0), mech.angular_momentum(p, b0)
    errs = []
    for max_step in (2.5e-4, 1.25e-4):
        it = CoordinateIntegrator(p, reduced=False, max_step=max_step)
        it.load(s0)
        for _ in range(100):
            it.step(Inputs.zero(p.n), H)
        b = to_bodies(p, it.state())
        errs.append(max(np.linalg.norm(mech.linear_momentum(p, b) - P0) / np.linalg.norm(P0),
                        np.linalg.norm(mech.angular_momentum(p, b) - H0) / np.linalg.norm(H0)))
    assert errs[0] < 1e-8
    assert np.log2(errs[0] / errs[1]) > 3.5, errs


def test_work_energy_balance_with_inputs_and_damping(cartesian):
    """E(T) - E(0) = integral of input power - integral of damper loss (trapezoid, O(h^2)). Measured:
    1.09e-7 and 2.72e-8 of the power scale at h = 4e-4 and 2e-4 s (6.8e-9 at 1e-4: the ratio stays 4.0)."""
    p = PlantParams.paper(k=1e3, c=20.0)
    results = []
    for h in (4e-4, 2e-4):
        it = cartesian("native", p, 4, h)
        it.load(to_bodies(p, excited_state(p, seed=4)))
        b = it.bodies()
        E0 = energy(p, b)
        work = loss = 0.0
        scale = 0.0
        for i in range(int(round(1.0 / h))):
            u = smooth_inputs(p, i * h)
            # the inputs are held over the step: the power at both ends uses the same inputs
            P_a, D_a = mech.input_power(p, b, u.f, u.M, u.F_d, u.M_d), mech.damping_power(p, b)
            it.step(u, h)
            b = it.bodies()
            P_b, D_b = mech.input_power(p, b, u.f, u.M, u.F_d, u.M_d), mech.damping_power(p, b)
            work += 0.5 * h * (P_a + P_b)
            loss += 0.5 * h * (D_a + D_b)
            scale += 0.5 * h * (abs(P_a) + abs(P_b) + D_a + D_b)
        results.append(abs(energy(p, b) - E0 - (work - loss)) / scale)
    assert loss > 0
    assert results[1] < 1e-5, results
    assert results[0] / results[1] > 3.0, results   # second-order quadrature: ~4x per halving


@pytest.mark.parametrize("kernel", KERNELS)
def test_reduced_model_conserves_energy(open_fmu, kernel):
    """The inelastic model over 3 s: numpy's CoordinateIntegrator(reduced=True), or PlantReduced's C model,
    which tests/fmus/test_native_plant_reduced.py holds to it to rounding."""
    p = PlantParams.paper()
    s0 = excited_state(p, seed=5)
    if kernel == "numpy":
        it = CoordinateIntegrator(p, reduced=True, max_step=1e-3)
        it.load(s0)
        coords = it.state
    else:
        it = NativePlant(open_fmu, p, max_step=1e-3, model="PlantReduced")
        it.load(to_bodies(p, s0))
        coords = lambda: to_coords(p, it.bodies())  # noqa: E731
    E0 = energy(p, to_bodies(p, coords()))
    for _ in range(3000):
        it.step(Inputs.zero(p.n), H)
    s = coords()
    assert abs(energy(p, to_bodies(p, s)) - E0) < 1e-9 * abs(E0)
    assert np.allclose(s.l, p.L) and np.allclose(s.dl, 0.0)
