"""The load controller (the paper's sec5): exact closed loop on the reduced model, minimum-norm allocation,
analytic desired cable rates, predicted convergence rates, the block and its errors."""
from __future__ import annotations

import numpy as np
import pytest

from components.control.ideal import IdealLoop, plant_accelerations
from components.control.load import LoadGains, LoadLaw, LoadState, reference_series
from components.control.load_block import LoadController
from components.control.reference import Reference, Trajectory
from components.errors import NumericalError, ParameterError
from components.manifold import E3, cross, expm_so3, hat, normalize
from components.kernel import kernel_variable
from components.plant.block import ElasticPlant, ReducedPlant
from components.plant.params import PlantParams, allocation_matrix

from support.plant_cases import excited_state

P = PlantParams.paper()
GAINS = LoadGains()
LAW = LoadLaw(P, GAINS)
PAPER = Trajectory()


def swinging_state(seed: int) -> LoadState:
    """The plant tests' excited state with rigid cables: far from the reference, cables far from q_d."""
    s = excited_state(P, seed=seed)
    omega = s.omega - np.sum(s.omega * s.q, axis=1)[:, None] * s.q
    return LoadState(np.array([0.3, 4.0, 4.6]), s.v_L, s.R_L, s.Omega_L, s.q, omega)


def near(traj: Trajectory, t: float, seed: int, dx: float, dq: float) -> LoadState:
    """A state within dx of the reference and with cables within dq of their desired directions."""
    rng = np.random.default_rng(seed)
    d = traj.evaluate(t)
    s = LoadState(d["x"] + dx * rng.standard_normal(3), d["v"] + dx * rng.standard_normal(3),
                  d["R"] @ expm_so3(dx * rng.standard_normal(3)), d["Omega"] + dx * rng.standard_normal(3),
                  np.tile(-E3, (P.n, 1)), np.zeros((P.n, 3)))
    return align(s, traj, t, dq, rng)


def align(s: LoadState, traj: Trajectory, t: float, dq: float = 0.0, rng=None, law=LAW) -> LoadState:
    """Cables on q_d with e_omega = 0 (a fixed point: q_d does not depend on q, w_d only weakly)."""
    ref = reference_series(traj.evaluate(t))
    for _ in range(30):
        c = law(s, ref)
        s.q, s.omega = c["q_d"], c["w_d"] - np.sum(c["w_d"] * c["q_d"], axis=1)[:, None] * c["q_d"]
    if dq:
        s.q = normalize(s.q + dq * rng.standard_normal(s.q.shape))
        s.omega = s.omega - np.sum(s.omega * s.q, axis=1)[:, None] * s.q
    return s


# -- the law, exactly ------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
def test_closed_loop_on_the_reduced_model_is_the_designed_one(seed):
    """With u_j applied as the quadrotor forces (R_j e3 = u_j/|u_j|, f_j = |u_j|), the reduced model's
    true accelerations satisfy the design equations: the cables pull the load with mu_j = q_j q_j^T mu~_j
    (not mu~_j: a cable can only pull along itself), and each cable turns as the cable law asks.
    The law uses the closed-loop accelerations in a_j; that they equal the plant's shows the
    algebraic loop u -> accelerations -> a_j -> u is solved exactly, not approximately."""
    s = swinging_state(seed)
    out = LAW(s, reference_series(PAPER.evaluate(0.4 + seed)))
    dv, dOm, dw, _ = plant_accelerations(LAW, s, out["u"])
    mu, mu_d = out["mu"], out["mu_d"]
    scale = max(np.max(np.abs(mu_d)), P.m_L * P.g)
    tol = 1e-10 * scale
    assert np.max(np.abs(P.m_L * (dv + P.g * E3) - mu.sum(0))) <= tol
    torque = sum(hat(P.r[j]) @ s.R.T @ mu[j] for j in range(P.n))
    assert np.max(np.abs(P.J_L @ dOm + cross(s.Omega, P.J_L @ s.Omega) - torque)) <= tol
    assert np.max(np.abs(mu_d.sum(0) - mu.sum(0))) > 1e3 * tol          # the test tells mu from mu~
    assert np.max(np.abs(dv - out["a"])) <= tol / P.m_L and np.max(np.abs(dOm - out["dOmega"])) <= tol
    q, w, k = s.q, s.omega, GAINS
    designed = (-k.k_q * out["e_q"] - k.k_omega * out["e_omega"] - np.sum(q * out["w_d"], axis=1)[:, None] * cross(w, q)
                - cross(q, cross(q, out["dw_d"])))
    assert np.max(np.abs(dw - designed)) <= 1e-10 * max(1.0, np.max(np.abs(designed)))


def test_zero_error_stays_zero_for_a_reference_turning_about_every_axis():
    """On the reference (x = x_d, v = v_d, R = R_d, Omega = Omega_d) with the cables on q_d, the true
    accelerations are the reference's: dv = dv_d and dOmega = dOmega_d. This checks the feedforward
    of M~, including hat(Omega_d) J_L Omega_d, which vanishes for the trajectories' yaw-only turns."""
    d = Trajectory("circle", radius=2.0, speed=1.0).evaluate(0.7)
    d.update(Omega=np.array([0.3, -0.2, 0.5]), dOmega=np.array([0.1, 0.4, -0.3]),
             ddOmega=np.array([0.2, 0.0, 0.1]), dddOmega=np.array([-0.1, 0.3, 0.0]))
    d["R"] = expm_so3(np.array([0.2, 0.1, -0.4]))
    ref = reference_series(d)
    s = LoadState(d["x"], d["v"], d["R"], d["Omega"], np.tile(-E3, (P.n, 1)), np.zeros((P.n, 3)))
    s.q = LAW(s, ref)["q_d"]
    out = LAW(s, ref)
    dv, dOm, _, _ = plant_accelerations(LAW, s, out["u"])
    assert np.max(np.abs(out["e_q"])) <= 1e-15 and np.max(np.abs(out["e_R"])) <= 1e-15
    assert np.max(np.abs(dv - d["a"])) <= 1e-11 and np.max(np.abs(dOm - d["dOmega"])) <= 1e-11


@pytest.mark.parametrize("seed", range(3))
def test_allocation_is_the_minimum_norm_solution(seed):
    s = swinging_state(seed)
    out = LAW(s, reference_series(PAPER.evaluate(1.0 + seed)))
    F, M, mu_d = out["F"], out["M"], out["mu_d"]
    A = allocation_matrix(P.r)
    nu, *_ = np.linalg.lstsq(A, np.concatenate([s.R.T @ F, M]), rcond=None)   # minimum-norm solution
    scale = np.max(np.abs(mu_d))
    assert np.max(np.abs(mu_d - nu.reshape(-1, 3) @ s.R.T)) <= 1e-12 * scale
    assert np.max(np.abs(mu_d.sum(0) - F)) <= 1e-12 * scale                                      # (cont2)
    assert np.max(np.abs(sum(hat(P.r[j]) @ s.R.T @ mu_d[j] for j in range(P.n)) - M)) <= 1e-12 * scale  # (cont3)


def test_measured_accelerations_equal_to_the_true_ones_give_the_same_thrusts():
    s = swinging_state(1)
    ref = reference_series(PAPER.evaluate(2.0))
    out = LAW(s, ref)
    s.a, s.dOmega, _, _ = plant_accelerations(LAW, s, out["u"])
    measured = LoadLaw(P, GAINS, accel_source="measured")(s, ref)
    assert np.max(np.abs(measured["u"] - out["u"])) <= 1e-10 * np.max(np.abs(out["u"]))


# -- desired cable rates -----------------------------------------------------------------------------
def flow(loop: IdealLoop, s: LoadState, t: float, h: float, substeps: int) -> LoadState:
    for k in range(substeps):
        s = loop.step(s, t + k * h / substeps, h / substeps)
    return s


def test_desired_cable_rates_are_the_time_derivatives_of_q_d_along_the_closed_loop():
    """w_d = q_d x dq_d and dw_d = q_d x ddq_d come from Taylor-mode integration of the closed loop.
    Check against central differences of q_d along the continuous closed loop (RK4 sub-steps of
    0.1 ms: (599/s * 1e-4 s)^5 / 120 ~ 6e-9 relative error per sub-step, far below the differences'
    O(h^2)). The tolerance is Richardson's: at h/2 the error is a third of |D(h) - D(h/2)|."""
    t = 1.3
    s = near(PAPER, t, seed=5, dx=2e-3, dq=2e-2)
    loop = IdealLoop(LAW, PAPER)
    c = loop.control(s, t)
    qd, wd, dwd = c["q_d"], c["w_d"], c["dw_d"]
    dq = cross(wd, qd)
    ddq = cross(dwd, qd) + cross(wd, dq)
    est = {}
    for h in (2e-3, 1e-3):
        m = int(round(h / 1e-4))
        qp = loop.control(flow(loop, s, t, h, m), t + h)["q_d"]
        qm = loop.control(flow(loop, s, t, -h, m), t - h)["q_d"]
        est[h] = ((qp - qm) / (2 * h), (qp - 2 * qd + qm) / h**2)
    for i, exact in enumerate((dq, ddq)):
        coarse, fine = est[2e-3][i], est[1e-3][i]
        err = np.max(np.abs(fine - exact))
        assert err <= 0.5 * np.max(np.abs(coarse - fine)) + 1e-6 * np.max(np.abs(exact)), (i, err)
    assert np.max(np.abs(dq)) > 1.0 and np.max(np.abs(ddq)) > 10.0      # not a trivially still cable


# -- convergence rates -------------------------------------------------------------------------------
def slow_root(a: float, b: float, c: float) -> float:
    """Decay rate of the slow mode of a s^2 + b s + c."""
    return (b - np.sqrt(b * b - 4 * a * c)) / (2 * a)


def fitted_rate(t, e) -> float:
    return -np.polyfit(t, np.log(e), 1)[0]


@pytest.mark.parametrize("gains, t_fit", [
    (GAINS, 0.3),                                            # the paper's: slow 1.0017/s, fast 599/s
    (LoadGains(k_x=36.0, k_v=20.0, k_R=20.0, k_Omega=30.0), 0.6),   # every gain distinct: 2/s and 18/s
])
def test_load_errors_decay_at_the_rates_the_gains_predict(gains, t_fit):
    """Ideal thrust, continuous feedback (u re-evaluated at each RK4 stage), hover reference, cables
    aligned: then m_L de_v = -m_L (k_x e_x + k_v e_v) exactly, and J_L de_Omega = -k_R e_R - k_Omega e_Omega
    to first order in the (1e-4) errors, so the slow rates are the slow roots of s^2 + k_v s + k_x and
    of J_11 s^2 + k_Omega s + k_R for the body-x component of e_R (the principal axes decouple). RK4
    at 4 ms is stable for 599/s fast modes (|R(-2.4)| = 0.56) and exact to (h/s)^5 on the slow ones.
    The fit starts when the fast modes are below 1e-5 of the slow ones; the rest is the O(e^2)
    nonlinearity (1e-8), so agreement to 1e-5 is expected."""
    law, hover = LoadLaw(P, gains), Trajectory("hover", center=(0.0, 0.0, 2.0))
    s = LoadState(np.array([1e-4, -0.5e-4, 2.0 + 1e-4]), np.zeros(3), expm_so3(np.array([1e-4, 0, 0])), np.zeros(3),
                  np.tile(-E3, (P.n, 1)), np.zeros((P.n, 3)))
    s = align(s, hover, 0.0, law=law)
    loop, h = IdealLoop(law, hover), 4e-3
    ts, ex, eR = [], [], []
    for k in range(1, 376):
        s = loop.step(s, (k - 1) * h, h)
        c = loop.control(s, k * h)
        ts.append(k * h), ex.append(np.linalg.norm(c["e_x"])), eR.append(abs(c["e_R"][0]))
    fit = slice(int(round(t_fit / h)), None)
    rate_x, rate_R = fitted_rate(ts[fit], ex[fit]), fitted_rate(ts[fit], eR[fit])
    assert rate_x == pytest.approx(slow_root(1.0, gains.k_v, gains.k_x), rel=1e-5)
    assert rate_R == pytest.approx(slow_root(P.J_L[0, 0], gains.k_Omega, gains.k_R), rel=1e-5)


def test_cable_errors_decay_as_the_critically_damped_cable_loop():
    """e_q'' + k_omega e_q' + k_q e_q = 0 to first order; with k_omega = 2 sqrt(k_q) its solution is
    (a + b t) exp(-sqrt(k_q) t). From e_q ~ 1e-3, after 0.3 s the bound is |e_q(0)| (1 + sqrt(k_q) t)
    exp(-sqrt(k_q) t) ~ 5e-9 for the paper's load gains; allow 10x for the e_omega(0) term."""
    s = near(Trajectory("hover", center=(0.0, 0.0, 2.0)), 0.0, seed=2, dx=1e-5, dq=1e-3)
    loop = IdealLoop(LAW, Trajectory("hover", center=(0.0, 0.0, 2.0)))
    e0 = np.max(np.linalg.norm(loop.control(s, 0.0)["e_q"], axis=1))
    s = flow(loop, s, 0.0, 0.3, 75)
    w = np.sqrt(GAINS.k_q)
    assert np.max(np.linalg.norm(loop.control(s, 0.3)["e_q"], axis=1)) <= 10 * e0 * (1 + w * 0.3) * np.exp(-w * 0.3)


def test_sampled_controller_tracks_the_paper_trajectory_from_an_aligned_start():
    """u held over 1 ms steps, as in co-simulation: from a state on the trajectory with aligned cables
    the continuous loop would keep zero error; sampling adds O(h) perturbations the loop rejects.
    Measured: |e_x| <= 2e-7 m, |e_q| <= 5e-4 over 0.4 s (limits below: 10x)."""
    s = near(PAPER, 0.0, seed=0, dx=0.0, dq=0.0)
    loop = IdealLoop(LAW, PAPER, hold=True)
    worst = np.zeros(3)
    for k in range(400):
        s = loop.step(s, k * 1e-3, 1e-3)
        c = loop.control(s, (k + 1) * 1e-3)
        worst = np.maximum(worst, [np.linalg.norm(c["e_x"]), np.linalg.norm(c["e_R"]),
                                   np.max(np.linalg.norm(c["e_q"], axis=1))])
    assert worst[0] <= 2e-6 and worst[1] <= 2e-5 and worst[2] <= 5e-3


# -- the block -----------------------------------------------------------------------------------------
def connect(ctrl: LoadController, *sources) -> None:
    for v in ctrl.interface.of("input"):
        ctrl.set(v.name, next(src.get(v.name) for src in sources if v.name in src.interface))


def test_every_input_is_an_output_of_the_plants_or_the_reference_by_name():
    ctrl = LoadController()
    for plant in (ReducedPlant(), ElasticPlant()):
        outs = set(plant.interface.names) | set(Reference().interface.names)
        missing = [v.name for v in ctrl.interface.of("input") if v.name not in outs]
        assert not missing
        # the physical parameters both declare start equal; `kernel` is each instance's own implementation
        shared = [v for v in ctrl.interface.of("parameter")
                  if v.name in plant.interface and v.name != kernel_variable().name]
        assert shared                                   # not vacuous: m_L, J_L, ... are compared
        for v in shared:
            assert plant.interface[v.name].start == v.start, v.name


def test_block_equals_the_law_and_rolls_back():
    """The block is the law exactly (the C model to 1e-12 of the largest |u_j|:
    tests/fmus/test_native_load_controller.py), and rolls back exactly, on itself or a new block."""
    plant, ref, ctrl = ReducedPlant(), Reference(), LoadController()
    plant.set("init.load.x[3]", 4.5)
    plant.initialize(0.0), ref.initialize(0.0)
    connect(ctrl, plant, ref)
    ctrl.initialize(0.0)
    s = plant.coords()
    out = LAW(LoadState(s.x_L, s.v_L, s.R_L, s.Omega_L, s.q, s.omega), reference_series(PAPER.evaluate(0.0)))
    u = np.array([[ctrl.get(f"ctrl.u[{j},{i}]") for i in (1, 2, 3)] for j in range(1, 5)])
    assert np.max(np.abs(u - out["u"])) == 0.0
    state = ctrl.get_state()
    names = [v.name for v in ctrl.interface.of("output")]
    ctrl.step(0.0, 1e-3)
    first = [ctrl.get(n) for n in names]
    for target in (ctrl, LoadController()):
        target.set_state(state)
        target.step(0.0, 1e-3)
        assert [target.get(n) for n in names] == first


def init_with(**params):
    b = LoadController()
    for k, v in params.items():
        b.set(k, v)
    b.initialize(0.0)


@pytest.mark.parametrize("name, value", [("k_x", 0.0), ("k_v", -600.0), ("k_R", float("nan")), ("k_Omega", 0.0),
                                         ("k_q", -1.0), ("k_omega", float("inf"))])
def test_non_positive_or_non_finite_gains_are_named(name, value):
    with pytest.raises(ParameterError) as e:
        init_with(**{name: value})
    assert e.value.name == name


def test_rank_deficient_attachments_and_bad_options_are_refused():
    line = {f"attach[{j}].r[{i}]": x for j, r in enumerate([(0, -1, 0), (0, -0.3, 0), (0, 0.3, 0), (0, 1, 0)], 1)
            for i, x in enumerate(r, 1)}
    with pytest.raises(ParameterError, match=r"attach\[j\]\.r.*rank 5 < 6"):
        init_with(**line)
    with pytest.raises(ParameterError, match="accel_source.*'plant'.*model, measured"):
        init_with(accel_source="plant")
    with pytest.raises(ParameterError, match="m_L"):
        init_with(m_L=0.0)


def test_a_cable_asked_for_no_force_keeps_its_direction():
    """A free-fall reference (dv_d = -g e3) with zero errors asks for F~ = 0, M~ = 0: mu~ = 0 has no
    direction, so q_d = q with zero desired rates, and every output stays finite."""
    hover = Trajectory("hover", center=(0.0, 0.0, 2.0))
    d = hover.evaluate(0.0)
    d["a"] = -P.g * E3
    s = LoadState(d["x"].copy(), np.zeros(3), np.eye(3), np.zeros(3), normalize(np.array([[0.1, 0, -1.0]] * 4)),
                  np.zeros((P.n, 3)))
    out = LAW(s, reference_series(d))
    assert not np.any(out["mu_d"]) and np.array_equal(out["q_d"], s.q)
    assert not np.any(out["w_d"]) and not np.any(out["dw_d"])
    assert all(np.all(np.isfinite(x)) for x in out.values())


def test_six_quadrotors_close_the_loop_exactly_too():
    p6 = PlantParams.paper(6)
    law = LoadLaw(p6, GAINS)
    rng = np.random.default_rng(3)
    q = normalize(np.tile(-E3, (6, 1)) + 0.3 * rng.standard_normal((6, 3)))
    w = cross(q, rng.standard_normal((6, 3)))
    s = LoadState(np.array([0.1, 4.1, 4.9]), rng.standard_normal(3), expm_so3(0.2 * rng.standard_normal(3)),
                  0.3 * rng.standard_normal(3), q, w)
    out = law(s, reference_series(PAPER.evaluate(0.9)))
    dv, dOm, _, _ = plant_accelerations(law, s, out["u"])
    tol = 1e-10 * np.max(np.abs(out["mu_d"]))
    assert np.max(np.abs(p6.m_L * (dv + p6.g * E3) - out["mu"].sum(0))) <= tol
    assert LoadController(n=6).interface["ctrl.u[6,3]"].unit == "N"


# -- inputs not set yet at the start (FMPy's SSP runner starts every connector at 0.0) -------------
def started_controller():
    """A controller initialised on a plant and reference (the defaults: 6.5 m apart, the start check off),
    and its input names."""
    plant, ref, ctrl = ReducedPlant(), Reference(), LoadController()
    plant.initialize(0.0), ref.initialize(0.0)
    ctrl.set("start_check", "off")
    connect(ctrl, plant, ref)
    ctrl.initialize(0.0)
    return ctrl, [v.name for v in ctrl.interface.of("input")]


def thrusts(ctrl) -> np.ndarray:
    return np.array([[ctrl.get(f"ctrl.u[{j},{i}]") for i in (1, 2, 3)] for j in range(1, 5)])


def test_inputs_still_zero_in_the_first_step_give_the_rest_command_with_one_warning():
    ctrl, names = started_controller()
    state = ctrl.get_state()
    for k in names:
        ctrl.set(k, 0.0)                                  # every connector at 0.0, as FMPy's runner starts
    ctrl.get("ctrl.u[1,1]")                               # evaluated before the step, and in it: one warning
    ctrl.step(0.0, 1e-3)
    u = thrusts(ctrl)
    # the rest command: each quadrotor carries its own weight and its share of the load's, vertically
    assert np.allclose(u[:, :2], 0.0, rtol=0, atol=1e-12)
    assert np.sum(u[:, 2]) == pytest.approx((P.m_L + P.n * P.m_Q) * P.g, rel=1e-12)
    assert all(ctrl.get(f"ctrl.e_x[{i}]") == 0.0 for i in (1, 2, 3))
    said = ctrl.drain_warnings()
    assert len(said) == 1 and "load.R is not a rotation" in said[0] and "rest command" in said[0]
    # from the second step on the same inputs are an error, named
    with pytest.raises(NumericalError, match=r"LoadController: load.R is not a rotation"):
        ctrl.step(1e-3, 1e-3)
    # a state saved before the first step brings the start-up rule back with it
    ctrl.set_state(state)
    for k in names:
        ctrl.set(k, 0.0)
    ctrl.step(0.0, 1e-3)
    assert np.array_equal(thrusts(ctrl), u)


@pytest.mark.parametrize("name, value, message", [
    ("cable[2].q[3]", -1.01, r"cable\[2\].q is not a unit vector \(norm 1.01\)"),
    ("load.R[1,2]", 0.01, r"load.R is not a rotation"),
    ("ref.R[3,3]", 0.0, r"ref.R is not a rotation"),
    ("cable[1].q[1]", float("nan"), r"input cable\[1\].q\[1\] is nan"),
])
def test_inputs_off_their_manifold_after_the_first_step_are_errors(name, value, message):
    ctrl, _ = started_controller()
    ctrl.step(0.0, 1e-3)
    ctrl.set(name, value)
    with pytest.raises(NumericalError, match=message):
        ctrl.step(1e-3, 1e-3)
    assert ctrl.drain_warnings() == []


def test_nan_is_an_error_even_in_the_first_step():
    ctrl, _ = started_controller()
    ctrl.set("load.v[2]", float("nan"))
    with pytest.raises(NumericalError, match=r"input load.v\[2\] is nan"):
        ctrl.step(0.0, 1e-3)
