"""Quadrotor attitude controller (Lee et al. 2010): convergence with J_Q dynamics, thrust-axis
tracking, the differentiated desired rates, zero thrust, limits, bad parameters, roll-back.
The block is the numpy reference; tests/fmus/test_native_attitude_controller.py holds the C model to it
step by step."""
from __future__ import annotations

import json

import numpy as np
import pytest

from components.control.attitude import AttitudeController, desired_attitude, log_so3
from components.errors import NumericalError, ParameterError
from components.interface import mat, vec
from components.manifold import E3, cross, expm_so3, hat, normalize, project_so3, vee
from components.plant.params import DEFAULT_J_Q

J = DEFAULT_J_Q
H = 1e-3
E1 = np.array([1.0, 0.0, 0.0])


def controller() -> AttitudeController:
    return AttitudeController()


def rigid_body(R, Om, M, h, substeps=4):
    """RK4 of R' = R hat(Om), J Om' = J Om x Om + M with M held (as the plant holds it)."""
    def f(R, Om):
        return R @ hat(Om), np.linalg.solve(J, cross(J @ Om, Om) + M)
    hs = h / substeps
    for _ in range(substeps):
        k1 = f(R, Om)
        k2 = f(R + hs / 2 * k1[0], Om + hs / 2 * k1[1])
        k3 = f(R + hs / 2 * k2[0], Om + hs / 2 * k2[1])
        k4 = f(R + hs * k3[0], Om + hs * k3[1])
        R = project_so3(R + hs / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]))
        Om = Om + hs / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return R, Om


def feed(b, u, R, Om):
    for k, x in zip(vec("u"), u):
        b.set(k, float(x))
    for k, x in zip(mat("quad.R"), R.ravel()):
        b.set(k, float(x))
    for k, x in zip(vec("quad.Omega"), Om):
        b.set(k, float(x))


def read(b, name):
    return np.array([b.get(k) for k in vec(name)])


def closed_loop(R0, u_of_t, T, **params):
    """Gauss-Seidel timing: the inputs of t + h are set, then do_step(t, h) evaluates them."""
    b = controller()
    for k, x in params.items():
        b.set(k, x)
    R, Om = R0.copy(), np.zeros(3)
    feed(b, u_of_t(0.0), R, Om)
    b.initialize(0.0)
    hist = []
    for k in range(int(round(T / H))):
        t = k * H
        u = u_of_t(t)
        hist.append((t, R.copy(), Om.copy(), u, b.get("quad.f"), read(b, "quad.M"), read(b, "e_R"), read(b, "b3_d")))
        R, Om = rigid_body(R, Om, read(b, "quad.M"), H)
        feed(b, u_of_t(t + H), R, Om)
        b.step(t, H)
    return b, hist


def angle(a, b):
    return float(np.arccos(np.clip(normalize(a) @ normalize(b), -1.0, 1.0)))


HOVER = np.array([0.0, 0.0, 0.755 * 9.81])


@pytest.mark.parametrize("deg, axis", [(60, (1, 0, 0)), (120, (1, 1, 0)), (170, (0, 1, 0.3)), (170, (1, 0, 0))])
def test_converges_from_large_attitude_errors(deg, axis):
    """Lee's controller converges from any error with Psi < 2 (angle < 180 deg). Roll/pitch:
    omega_n = sqrt(k_R / J) / eps = 250 rad/s critically damped, yaw 177 rad/s at zeta 0.71: after
    0.3 s any error has decayed by more than exp(-40) from its peak."""
    R0 = expm_so3(np.deg2rad(deg) * normalize(np.array(axis, dtype=float)))
    _, hist = closed_loop(R0, lambda t: HOVER, 0.3)
    t, R, Om, *_ = hist[-1]
    assert angle(R[:, 2], HOVER) <= 1e-6
    assert np.linalg.norm(hist[-1][6]) <= 1e-6 and np.linalg.norm(Om) <= 1e-4
    assert all(np.all(np.isfinite(x[5])) for x in hist)


def u_moving(t):
    return np.array([3.0 * np.sin(2.0 * t), 2.0 * np.cos(3.0 * t), 10.0])


def test_thrust_axis_tracks_a_moving_demand():
    """b3 = R e3 follows u / |u| (tilts up to 0.35 rad, rates up to 0.7 rad/s). Measured: 8e-6 rad
    after the start transient. The differentiated feedforward lags by h/2, a rate error of
    ~(h/2) |dOmega_d| = 1e-3 rad/s; the loop turns it into (k_Omega/eps) 1e-3 / (k_R/eps^2) ~ 1e-5 rad."""
    R0 = desired_attitude(normalize(u_moving(0.0)), E1, E3)
    _, hist = closed_loop(R0, u_moving, 2.0)
    worst = max(angle(R[:, 2], u) for t, R, _, u, *_ in hist if t >= 0.2)
    assert worst <= 3e-5
    for t, R, _, u, f, *_ in hist[::100]:
        assert f == pytest.approx(u @ R[:, 2], rel=1e-14)


def test_differentiated_desired_rates_lag_by_half_a_step():
    """Omega_d is a backward difference (= Omega_d(t - h/2) + O(h^2)) and dOmega_d a second one
    (= dOmega_d(t - h) + O(h^2)): errors below h/2 max|dOmega_d| and h max|ddOmega_d| (+ 20 %)."""
    b = controller()
    feed(b, u_moving(0.0), np.eye(3), np.zeros(3))
    b.initialize(0.0)
    law = b._law

    def Rd(t):
        return desired_attitude(normalize(u_moving(t)), E1, E3)

    def rate(t, dt=1e-5):                           # central difference: O(dt^2) ~ 1e-10
        return vee(Rd(t).T @ (Rd(t + dt) - Rd(t - dt)) / (2 * dt))

    ts = np.arange(0.0, 1.0, H)
    Om = np.array([rate(t) for t in ts])
    dOm = np.gradient(Om, H, axis=0)
    ddOm = np.gradient(dOm, H, axis=0)
    for k, t in enumerate(ts[1:], 1):
        feed(b, u_moving(t), np.eye(3), np.zeros(3))
        b.step(t - H, H)
        if k >= 3:
            mem = b.memory()
            assert np.linalg.norm(mem["Omega_d"] - Om[k]) <= 1.2 * H / 2 * np.max(np.abs(dOm)) + 1e-9
            assert np.linalg.norm(mem["dOmega_d"] - dOm[k]) <= 1.2 * H * np.max(np.abs(ddOm)) + 1e-6
    assert law is b._law


def test_zero_thrust_demand_keeps_the_last_direction_and_stays_finite():
    tilted = np.array([1.0, 0.0, 5.0])
    b, hist = closed_loop(np.eye(3), lambda t: tilted if t < 0.1 else np.zeros(3), 0.2)
    for t, R, Om, u, f, M, e_R, b3 in hist:
        assert np.isfinite(f) and np.all(np.isfinite(M)) and np.all(np.isfinite(b3))
    assert angle(hist[-1][7], tilted) <= 1e-12 and hist[-1][4] == 0.0
    b2, hist = closed_loop(np.eye(3), lambda t: np.zeros(3), 0.01)     # zero from the start: level
    assert np.allclose(hist[-1][7], E3) and np.all(np.isfinite(hist[-1][5]))
    b3, hist = closed_loop(np.eye(3), lambda t: np.array([4.0, 0.0, 0.0]), 0.01)  # u along the heading b1
    assert np.allclose(hist[-1][7], E1) and np.all(np.isfinite(hist[-1][5]))


def test_thrust_and_moment_limits():
    R = expm_so3(np.array([0.0, 2.0, 0.0]))         # thrust axis 115 deg away: u . R e3 < 0
    b = controller()
    feed(b, HOVER, R, np.zeros(3))
    b.initialize(0.0)
    assert b.get("quad.f") == 0.0 and HOVER @ R[:, 2] < 0
    b = controller()
    for k, x in (("f_max", 5.0), ("M_max", 0.1)):
        b.set(k, x)
    feed(b, HOVER, R, np.zeros(3))
    b.initialize(0.0)
    assert b.get("quad.f") == 0.0
    assert np.max(np.abs(read(b, "quad.M"))) == pytest.approx(0.1, abs=0)
    feed(b, 2 * HOVER, np.eye(3), np.zeros(3))
    assert b.get("quad.f") == 5.0


@pytest.mark.parametrize("name, value", [("eps", 0.0), ("k_R", -1.0), ("k_Omega", float("nan")), ("tau_d", -0.1),
                                         ("u_min", -1.0), ("J_Q[1,2]", 1e-3), ("J_Q[3,3]", -0.1), ("b1[1]", 0.0)])
def test_bad_parameters_are_named(name, value):
    b = controller()
    b.set(name, value)
    with pytest.raises(ParameterError) as e:
        b.initialize(0.0)
    assert e.value.name.split("[")[0] == name.split("[")[0]


def test_upper_thrust_limit_below_the_lower_is_refused():
    b = controller()
    b.set("f_min", 2.0), b.set("f_max", 1.0)
    with pytest.raises(ParameterError, match="f_max.*> f_min"):
        b.initialize(0.0)


def test_log_so3_inverts_expm():
    for w in (np.array([1e-9, 0, 0]), np.array([0.3, -0.2, 0.1]), np.array([0.0, 2.5, 1.0])):
        assert np.allclose(log_so3(expm_so3(w)), w, rtol=0, atol=1e-12)


def test_roll_back_and_re_evaluation_at_one_time_give_identical_outputs():
    """Roll-back through the FMU state encoding (JSON) into the same and a fresh instance; and a
    second evaluation at the same clock (what `get` does after inputs are set) must not count as a
    sample of the differentiator."""
    from fmus.state_codec import decode, encode

    outs = [v.name for v in AttitudeController.interface.of("output")]

    def drive(b, k0, k1, extra_get=False):
        seen = []
        R = expm_so3(np.array([0.2, -0.1, 0.05]))
        for k in range(k0, k1):
            t = k * H
            feed(b, u_moving(t + H), R, np.array([0.1, 0.0, -0.2]))
            b.step(t, H)
            if extra_get:
                feed(b, u_moving(t + H), R, np.array([0.1, 0.0, -0.2]))
                b.evaluate()
            seen.append([b.get(n) for n in outs])
        return seen

    b = controller()
    feed(b, u_moving(0.0), np.eye(3), np.zeros(3))
    b.initialize(0.0)
    drive(b, 0, 10)
    state = json.loads(json.dumps(encode(b.get_state())))
    first = drive(b, 10, 30)
    for target in (b, AttitudeController()):
        target.set_state(decode(state))
        assert drive(target, 10, 30) == first
    b.set_state(decode(state))
    assert drive(b, 10, 30, extra_get=True) == first


def test_quad_signals_are_the_plants_with_the_instance_index_dropped():
    """The orchestrator maps instance j's quad.X to the plant's quad[j].X: names, units, types agree
    and causalities are opposite."""
    from components.plant.interface import plant_interface

    plant = plant_interface(4)
    for v in AttitudeController.interface.variables:
        if v.name.startswith("quad."):
            other = plant[v.name.replace("quad.", "quad[3].")]
            assert (other.unit, other.type) == (v.unit, v.type)
            assert {v.causality, other.causality} == {"input", "output"}


def test_heading_along_the_thrust_axis_after_motion_stays_finite():
    """b1 = e1 and a demand turning onto e1 after the last desired b1 was e1 too: both headings are
    along b3, the least aligned coordinate axis is used."""
    b, hist = closed_loop(np.eye(3), lambda t: HOVER if t < 0.005 else np.array([4.0, 0.0, 0.0]), 0.01)
    assert np.allclose(hist[-1][7], E1) and all(np.all(np.isfinite(x[5])) for x in hist)
    R_d = desired_attitude(E1, E1, E1)
    assert np.allclose(R_d.T @ R_d, np.eye(3)) and np.allclose(R_d[:, 2], E1)


def test_a_zero_attitude_in_the_first_step_is_taken_for_an_input_not_set_yet():
    """FMPy's SSP runner starts every connector at 0.0: quad.R = 0 in the first step gives the
    outputs for the quadrotor at its desired attitude, not turning (f = u . b3_d, M = 0 at the
    first samples), with one warning; from the second step on it is an error."""
    b = controller()
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    feed(b, HOVER, np.zeros((3, 3)), np.zeros(3))
    b.step(0.0, H)
    assert b.get("quad.f") == pytest.approx(np.linalg.norm(HOVER), rel=1e-15)
    assert np.array_equal(read(b, "quad.M"), np.zeros(3))
    said = b.drain_warnings()
    assert len(said) == 1 and "quad.R is not a rotation" in said[0]
    with pytest.raises(NumericalError, match=r"AttitudeController: quad.R is not a rotation .*t = 0.002 s"):
        b.step(H, H)


def test_an_attitude_off_so3_after_the_first_step_is_an_error():
    b = controller()
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    b.step(0.0, H)
    feed(b, HOVER, 1.001 * np.eye(3), np.zeros(3))
    with pytest.raises(NumericalError, match=r"quad.R is not a rotation \(max \|R\^T R - I\| = 0.002"):
        b.step(H, H)
