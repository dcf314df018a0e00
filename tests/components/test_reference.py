"""Reference trajectories: analytic derivatives, attitudes on SO(3), smooth start, bad parameters; the
tolerance and the random trajectories that hold the C model to Trajectory.evaluate (the numpy
reference) in tests/fmus/test_native_reference.py."""
from __future__ import annotations

import math

import numpy as np
import pytest

from components.control.reference import POS_NAMES, RATE_NAMES, Reference, Trajectory
from components.errors import ParameterError
from components.interface import mat, vec
from components.manifold import E3, orthonormality_error, vee

CASES = {
    "paper": Trajectory(),
    "paper, smooth start from a point": Trajectory(ramp_time=4.0, ramp_from=(1.5, 2.5, 2.5)),
    "circle": Trajectory("circle", center=(1.0, -2.0, 3.0), radius=2.0, speed=-1.5, ramp_time=2.0, yaw=0.3),
    "circle, auto heading from a turned load": Trajectory("circle", radius=2.0, speed=1.5, ramp_time=2.0,
                                                          ramp_from_yaw=-2.5),
    "line": Trajectory("line", center=(0.0, 1.0, 2.0), direction=(1.0, 1.0, 0.5), speed=0.8, ramp_time=1.5),
    "hover": Trajectory("hover", center=(0.5, 0.5, 2.0), yaw=1.0),
}
TIMES = (0.37, 1.1, 2.9, 6.3)          # inside and after the ramps
CHAIN = list(zip(POS_NAMES, POS_NAMES[1:])) + list(zip(RATE_NAMES, RATE_NAMES[1:]))


def central(traj, t, name, h):
    return (traj.evaluate(t + h)[name] - traj.evaluate(t - h)[name]) / (2 * h)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("t", TIMES)
def test_every_derivative_is_the_time_derivative_of_the_one_below(case, t):
    """Central differences err by C h^2 (+ O(h^4)): the error at h/2 is a third of the difference
    between the estimates at h and h/2. A wrong analytic derivative leaves an error that does not
    shrink with h, so it cannot pass the bound; 1e-9 covers round-off (1e-16 |f| / h)."""
    traj, h = CASES[case], 2e-3
    d = traj.evaluate(t)
    for low, high in CHAIN:
        d1, d2 = central(traj, t, low, h), central(traj, t, low, h / 2)
        err = np.max(np.abs(d2 - d[high]))
        assert err <= 0.5 * np.max(np.abs(d1 - d2)) + 1e-9, (case, low, high, err)


@pytest.mark.parametrize("case", CASES)
def test_attitude_is_a_rotation_and_omega_is_its_body_rate(case):
    traj, h = CASES[case], 1e-4
    for t in TIMES:
        d = traj.evaluate(t)
        assert orthonormality_error(d["R"]) <= 1e-12 and abs(np.linalg.det(d["R"]) - 1) <= 1e-12
        dR = (traj.evaluate(t + h)["R"] - traj.evaluate(t - h)["R"]) / (2 * h)
        # O(h^2) truncation: h^2/6 |Omega|^3 < 1e-8 for these rates; round-off 1e-16/h = 1e-12
        assert np.max(np.abs(vee(d["R"].T @ dR) - d["Omega"])) <= 1e-7


def test_paper_trajectory_and_heading_are_the_papers():
    traj = Trajectory()
    for t in (0.0, 0.8, 3.3, 12.0):
        d = traj.evaluate(t)
        x = [1.2 * math.sin(0.4 * math.pi * t), 4.2 * math.cos(0.2 * math.pi * t), 5.0]
        assert np.allclose(d["x"], x, rtol=0, atol=1e-14)
        v = d["v"]
        e3v = np.cross(E3, v)
        R = np.column_stack([v / np.linalg.norm(v), e3v / np.linalg.norm(e3v), E3])
        assert np.allclose(d["R"], R, rtol=0, atol=1e-13)


def test_smooth_start_begins_at_rest_and_joins_the_path_continuously():
    T = 3.0
    traj = Trajectory("circle", center=(0.0, 0.0, 2.0), radius=1.5, speed=2.0, ramp_time=T, ramp_from=(0.2, 0.1, 0.5))
    d0 = traj.evaluate(0.0)
    assert np.allclose(d0["x"], [0.2, 0.1, 0.5], rtol=0, atol=1e-15)
    for name in POS_NAMES[1:] + RATE_NAMES:
        assert np.max(np.abs(d0[name])) <= 1e-15, name
    # every published derivative is continuous where the ramp ends (jump -> 0 linearly in dt)
    for dt in (1e-5, 1e-6):
        a, b = traj.evaluate(T - dt), traj.evaluate(T + dt)
        for name in POS_NAMES + RATE_NAMES:
            assert np.max(np.abs(a[name] - b[name])) <= 1e3 * dt, name
    # after the ramp: full speed on the circle, a T/2 behind the unwarped clock
    free = Trajectory("circle", center=(0.0, 0.0, 2.0), radius=1.5, speed=2.0)
    for t in (T, 5.0):
        assert np.allclose(traj.evaluate(t)["x"], free.evaluate(t - T / 2)["x"], rtol=0, atol=1e-13)
        assert np.isclose(np.linalg.norm(traj.evaluate(t)["v"]), 2.0, rtol=1e-13)


def test_fixed_heading_and_hover():
    d = Trajectory("hover", center=(1.0, 2.0, 3.0), yaw=0.5).evaluate(7.0)
    assert np.allclose(d["x"], [1, 2, 3]) and not np.any(d["v"])
    c, s = math.cos(0.5), math.sin(0.5)
    assert np.allclose(d["R"], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    d = Trajectory("line", direction=(0.0, 0.0, 1.0)).evaluate(1.0)      # vertical: auto -> fixed
    assert np.allclose(d["R"], np.eye(3)) and np.allclose(d["v"], [0, 0, 1])


def test_auto_heading_with_a_smooth_start_begins_at_the_loads_heading():
    """The user's circle (entered at (r, 0), where the tangent heads 90 degrees): heading = "auto" with a
    smooth start begins at ramp_from_yaw, turning the short way (|turn| <= pi), and from the ramp's end on
    is the tangent heading; "tangent" keeps the paper's heading from t = 0."""
    T = 2.0
    circle = dict(kind="circle", center=(0.0, 0.0, 5.0), radius=1.0, speed=0.5, ramp_time=T, ramp_from=(0.0, 0.0, 5.0))
    tangent = Trajectory(heading="tangent", **circle)
    assert np.allclose(tangent.evaluate(0.0)["R"], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], rtol=0, atol=1e-15)
    for start in (0.0, 3.0, -2.5, 0.5 * math.pi + math.pi):
        auto = Trajectory(ramp_from_yaw=start, **circle)
        turn = auto.heading_offset
        assert abs(turn) <= math.pi and math.isclose(math.remainder(turn - (start - 0.5 * math.pi), 2 * math.pi), 0.0,
                                                     abs_tol=1e-15)
        d0 = auto.evaluate(0.0)
        c, s = math.cos(start), math.sin(start)
        assert np.allclose(d0["R"], [[c, -s, 0], [s, c, 0], [0, 0, 1]], rtol=0, atol=1e-15), start
        assert all(np.max(np.abs(d0[name])) <= 1e-15 for name in RATE_NAMES)      # at rest, as x_d
        for t in (T, T + 1.7):
            assert np.allclose(auto.evaluate(t)["R"], tangent.evaluate(t)["R"], rtol=0, atol=1e-15)
            assert np.allclose(auto.evaluate(t)["Omega"], tangent.evaluate(t)["Omega"], rtol=0, atol=1e-15)
    # no smooth start, or another heading rule: nothing fades
    assert Trajectory(kind="circle", ramp_from_yaw=1.0).heading_offset == 0.0
    assert Trajectory(heading="fixed", ramp_from_yaw=1.0, **circle).heading_offset == 0.0
    assert Trajectory(heading="tangent", ramp_from_yaw=1.0, **circle).heading_offset == 0.0


@pytest.mark.parametrize("kw, name", [
    (dict(kind="spiral"), "trajectory"), (dict(heading="north"), "heading"),
    (dict(kind="circle", radius=0.0), "radius"), (dict(ramp_time=-1.0), "ramp_time"),
    (dict(kind="line", direction=(0.0, 0.0, 0.0)), "direction"),
    (dict(kind="hover", heading="tangent"), "heading"),
    (dict(kind="line", direction=(0.0, 0.0, 2.0), heading="tangent"), "heading"),
])
def test_bad_parameters_are_named(kw, name):
    with pytest.raises(ParameterError) as e:
        Trajectory(**kw)
    assert e.value.name == name


def test_block_reports_unknown_trajectory_with_the_allowed_names():
    b = Reference()
    b.set("trajectory", "figure8")
    with pytest.raises(ParameterError, match="trajectory.*figure8.*paper, hover, line, circle"):
        b.initialize(0.0)


def _outputs(b):
    return [b.get(v.name) for v in b.interface.of("output")]


def test_block_publishes_the_trajectory_at_the_end_of_each_step_and_rolls_back():
    """Trajectory.evaluate exactly (the C model to TOL: tests/fmus/test_native_reference.py)."""
    b = Reference()
    for k, v in (("trajectory", "circle"), ("ramp_time", 1.0), ("radius", 2.0)):
        b.set(k, v)
    b.initialize(0.5)
    traj, atol = b.trajectory(), 0.0
    assert np.allclose([b.get(k) for k in vec("ref.x")], traj.evaluate(0.5)["x"], rtol=0, atol=atol)
    b.step(0.5, 0.01)
    assert np.allclose([b.get(k) for k in mat("ref.R")], traj.evaluate(0.51)["R"].ravel(), rtol=0, atol=atol)
    state = b.get_state()
    first = []
    for k in range(5):
        b.step(0.51 + 0.01 * k, 0.01)
        first.append(_outputs(b))
    for target in (b, Reference()):        # the same instance, and a fresh one
        target.set_state(state)
        again = []
        for k in range(5):
            target.step(0.51 + 0.01 * k, 0.01)
            again.append(_outputs(target))
        assert again == first


def test_kernel_parameter_is_the_backends_choice():
    """The block is the numpy implementation whatever `kernel` says (the C model refuses a bad one:
    tests/fmus/test_native_reference.py)."""
    assert Reference.interface["kernel"].start == "native"
    b = Reference()
    b.set("kernel", "fortran")
    b.initialize(0.0)
    assert b.get("ref.x[3]") == 5.0
