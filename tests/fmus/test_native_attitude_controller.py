"""The native AttitudeController FMU (components/native/models/attitude_controller.c around
attitude_law.c) against the Python block, the oracle: outputs, every parameter message, the non-finite
input and the not-yet-valid attitude, the differentiator's memory through FMU states.

Outputs: tests/components/test_control_attitude_native.py's bound, TOL units of rounding on each output's scale
(its module docstring says why), the scales from the block's memory. The rotation decision inside
the kernel's flagging margin (ROTATION_FLAG_TOL to MANIFOLD_TOL), which the block leaves to numpy's
manifold_problem, is made in C.
"""
from __future__ import annotations

import numpy as np
import pytest

from components.control.attitude import AttitudeController
from components.errors import NumericalError
from components.interface import mat, vec
from components.manifold import MANIFOLD_TOL, expm_so3
from support.native_oracle import (assert_numpy_refused, assert_refused_alike, assert_state_reruns, fmu_error,
                                   native_fixtures, oracle)
from support.attitude import (COND_MAX, HOVER, OFF, OUTPUTS, ROTATION_FLAG_TOL, TOL, conditioning, deviations,
                              heading, memories, reference_run, scaled, sequence)
from support.attitude import run as run_numpy

# the random sequences' numpy runs are made once per worker (support.attitude.reference_run)
pytestmark = pytest.mark.xdist_group("attitude_sequences")

NAME = "AttitudeController"
FMI_WARNING = 1


fmu_path, native = native_fixtures(NAME)


def inputs(u, R, Om) -> dict:
    names = vec("u") + mat("quad.R") + vec("quad.Omega")
    return dict(zip(names, map(float, np.concatenate([u, np.ravel(R), Om]))))


def feed(target, u, R, Om) -> None:
    """The same inputs into an FMU instance or a block."""
    values = inputs(u, R, Om)
    if isinstance(target, AttitudeController):
        for k, x in values.items():
            target.set(k, x)
    else:
        target.set_values(values)


def outputs(target) -> dict:
    if isinstance(target, AttitudeController):
        return {k: target.get(k) for k in OUTPUTS}
    return dict(zip(OUTPUTS, target.reals(OUTPUTS)))


def warnings(inst) -> list[str]:
    said = [text for status, text in inst.messages if status == FMI_WARNING]
    inst.messages.clear()
    return said


def started(target, steps: int = 3):
    """Hover, then three steps towards a tilted attitude (test_control_attitude_native.started)."""
    R = expm_so3(np.array([0.2, -0.1, 0.05]))
    for k in range(steps):
        feed(target, HOVER + [0.1 * k, 0.0, 0.0], R, np.array([0.1, 0.0, -0.2]))
        target_step(target, k * 1e-3, 1e-3)
    return target


def target_step(target, t, h) -> None:
    if isinstance(target, AttitudeController):
        target.step(t, h)
    else:
        target.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def pair(native, **params):
    """An FMU instance and the block, both at hover and initialised at t = 0."""
    inst = native(0.0, **params)
    feed(inst, HOVER, np.eye(3), np.zeros(3))
    inst.fmu.exitInitializationMode()
    b = oracle(NAME, "numpy", **params)
    feed(b, HOVER, np.eye(3), np.zeros(3))
    b.initialize(0.0)
    return inst, b


def assert_near_block(got: dict, b, dt: float = np.inf, **params) -> None:
    """The FMU's outputs `got` within TOL of the block's now, on the scales of its memory and inputs
    (test_control_attitude_native.deviations; dt: the smallest step so far)."""
    names = ("k_R", "k_Omega", "eps", "tau_d", "u_min")
    full = {**{k: AttitudeController.interface[k].start for k in names}, **params}
    u, Om = (np.array([b.get(k) for k in vec(x)]) for x in ("u", "quad.Omega"))
    want = (outputs(b), memories(b), dt, u, Om)
    assert max(deviations(full, [(got, *want[1:])], [want]).values()) <= TOL


# -- outputs ---------------------------------------------------------------------------------------------
def run(target, events, t0=0.0):
    """test_control_attitude_native.run on an FMU instance or a block: the outputs after initialisation and
    after each event ('step', or 'again': new inputs at the same clock, then a get)."""
    _, h, u, R, Om = events[0]
    feed(target, u, R, Om)
    if isinstance(target, AttitudeController):
        target.initialize(t0)
    else:
        target.fmu.exitInitializationMode()
    t, seen = t0, [outputs(target)]
    for kind, h, u, R, Om in events[1:]:
        feed(target, u, R, Om)
        if kind == "step":
            target_step(target, t, h)
            t += h
        seen.append(outputs(target))
    return seen


@pytest.mark.parametrize("first", range(0, 120, 10))
def test_random_sequences_equal_the_blocks(native, first):
    """Seeds first .. first + 9 of test_control_attitude_native's random sequences (limits on or off, the
    filter on or off, thrust demands below u_min, along the heading, jumps, inputs changed at the same
    clock; test_random_sequences_take_every_branch there): within TOL of the block on the scales of
    that file (the block's memories give the conditioning)."""
    worst = {}
    for seed in range(first, first + 10):
        params, events, want = reference_run(seed)
        got = run(native(0.0, **params), events)
        if max(conditioning(*m, heading(params))[1] for _, m, *_ in want) > COND_MAX:
            continue
        mine = [(out, *rest) for out, (_, *rest) in zip(got, want)]
        for name, d in deviations(params, mine, want).items():
            worst[name] = max(worst.get(name, 0.0), d)
    assert max(worst.values()) <= TOL, worst


def test_heading_fallbacks_match(native):
    """u along the heading b1 = e1 right after hovering: the fallback heading (last R_d's x axis) is along
    b3 too, so the coordinate axis least aligned with b3 is used (R_d turns by 120 deg); then u along
    -b1 (the fallback heading), zero (the last direction kept), and back to hover."""
    us = [HOVER, HOVER, 4.0 * np.eye(3)[0], 4.0 * np.eye(3)[0], -4.0 * np.eye(3)[0], np.zeros(3), HOVER, HOVER]
    events = [("step", 1e-3, u, np.eye(3), np.array([0.1, -0.2, 0.3])) for u in us]
    params = dict(k_R=0.6, k_Omega=0.12, eps=0.04, tau_d=0.0, u_min=1e-3)
    _, ref = run_numpy("numpy", params, events)
    got = [(out, *rest) for out, (_, *rest) in zip(run(native(0.0, **params), events), ref)]
    assert max(deviations(params, got, ref).values()) <= TOL
    assert [conditioning(*m, heading(params))[0] for _, m, *_ in ref] == [0, 0, 2, 1, 1, 1, 0, 0]
    assert np.allclose(ref[2][1][1]["R_d"], [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def test_instances_are_independent(native):
    """Two instances with different gains stepped interleaved: each as when run alone."""
    params, events = sequence(3, 30)
    other = dict(params, k_R=2 * params["k_R"])
    alone = [run(native(0.0, **p), events) for p in (params, other)]
    pair_ = [native(0.0, **p) for p in (params, other)]
    for inst in pair_:
        feed(inst, *events[0][2:])
        inst.fmu.exitInitializationMode()
    t, together = 0.0, [[outputs(inst) for inst in pair_]]
    for kind, h, u, R, Om in events[1:]:
        for inst in pair_:
            feed(inst, u, R, Om)
            if kind == "step":
                target_step(inst, t, h)
        t += h if kind == "step" else 0.0
        together.append([outputs(inst) for inst in pair_])
    for j in range(2):
        assert alone[j] == [row[j] for row in together]


def test_outputs_in_initialization_mode_are_those_after_it(native):
    inst = native(0.5, k_R=0.8)
    feed(inst, HOVER + [1.0, 0.0, 0.0], expm_so3(np.array([0.1, 0.0, 0.0])), np.array([0.0, 0.2, 0.0]))
    early = outputs(inst)
    inst.fmu.exitInitializationMode()
    assert outputs(inst) == early
    b = oracle(NAME, "numpy", k_R=0.8)
    feed(b, HOVER + [1.0, 0.0, 0.0], expm_so3(np.array([0.1, 0.0, 0.0])), np.array([0.0, 0.2, 0.0]))
    b.initialize(0.5)
    assert_near_block(early, b, k_R=0.8)
    assert early["quad.M[1]"] != 0.0
    assert inst.messages == []


# -- parameters ------------------------------------------------------------------------------------------
NAN, INF = float("nan"), float("inf")
BAD_PARAMETERS = [
    {"J_Q[2,3]": NAN}, {"J_Q[1,1]": INF, "J_Q[3,3]": NAN}, {"J_Q[1,2]": 1e-3}, {"J_Q[3,3]": -0.012},
    {"J_Q[1,1]": 0.0, "J_Q[2,2]": 0.0, "J_Q[3,3]": 0.0}, {"J_Q[1,2]": 0.01, "J_Q[2,1]": 0.01},
    dict(k_R=0.0), dict(k_Omega=-0.1), dict(eps=NAN), dict(eps=-INF), dict(tau_d=-1e-3), dict(f_min=-1.0),
    dict(f_max=-2.0), dict(M_max=INF), dict(u_min=-1e-300), dict(f_max=1.0, f_min=2.0), dict(f_max=2.0, f_min=2.0),
    {"b1[1]": 0.0}, {"b1[1]": 1e-170}, {"b1[2]": NAN}, dict(kernel="fortran"), dict(kernel=""), dict(kernel="it's"),
    {"J_Q[2,3]": NAN, "k_R": -1.0, "kernel": "x"}, {"k_R": 0.0, "b1[1]": 0.0, "f_max": 1.0, "f_min": 3.0},
    {"b1[1]": 0.0, "kernel": "Native"}, {"u_min": NAN, "k_R": -1.0},
]


@pytest.mark.parametrize("params", BAD_PARAMETERS, ids=range(len(BAD_PARAMETERS)))
def test_a_bad_parameter_fails_initialisation_with_the_blocks_message(native, params):
    assert_refused_alike(NAME, native(**params), params)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")     # the block's |b1| of 1e200
@pytest.mark.parametrize("params", [{"u_min": -0.0, "f_max": 0.0, "f_min": 5.0}, {"b1[1]": 1e-150, "b1[2]": -1e200},
                                    {"J_Q[1,2]": 1e-12, "J_Q[2,1]": 0.0}, {"tau_d": 0.02, "M_max": 0.05}])
def test_parameters_at_the_edges_are_taken_as_the_block_takes_them(native, params):
    """-0.0 >= 0, f_max = 0 (no limit) below f_min, a tiny or huge heading, J_Q asymmetric within 1e-9 of its
    scale (the kernel gets 0.5 (J + J^T)): accepted, and the steps are the block's bits."""
    inst, b = pair(native, **params)
    assert_near_block(outputs(started(inst)), started(b), 1e-3, **params)


def test_the_numpy_kernel_is_refused_with_the_way_to_it(native):
    assert_numpy_refused(NAME, native(kernel="numpy"))


# -- inputs ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("where", ["u[2]", "quad.R[1,3]", "quad.Omega[3]"])
@pytest.mark.parametrize("bad", [NAN, -INF])
def test_a_non_finite_input_is_the_blocks_error_and_changes_nothing(native, where, bad):
    """At initialisation and in the fourth step: the block's NumericalError, the step rejected; after the
    rejected step a get samples at its end (t + h) as the block does, and from the state saved before
    it the same step with valid inputs gives the block's outputs."""
    inst = native(0.0, **{where: bad})
    feed(inst, HOVER, np.eye(3), np.zeros(3))
    inst.set_values({where: bad})
    assert fmu_error(inst, inst.fmu.exitInitializationMode) == \
        f"{NAME}.exit_initialization_mode failed: NumericalError: {NAME}: non-finite input at t = 0 s"
    inst, b = pair(native)
    started(inst), started(b)
    saved = inst.fmu.getFMUstate()
    inst.set_values({where: bad})
    b.set(where, bad)
    with pytest.raises(NumericalError) as e:
        b.step(3e-3, 1e-3)
    assert fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=3e-3, communicationStepSize=1e-3)) == \
        f"{NAME}.do_step(t=0.003, h=0.001) failed: NumericalError: {e.value}"
    assert str(e.value) == f"{NAME}: non-finite input at t = 0.004 s"
    inst.messages.clear()
    feed(inst, HOVER, np.eye(3), np.zeros(3))
    feed(b, HOVER, np.eye(3), np.zeros(3))
    assert_near_block(outputs(inst), b, 1e-3)
    inst.fmu.setFMUstate(saved)
    feed(inst, HOVER, np.eye(3), np.zeros(3))
    inst.fmu.doStep(currentCommunicationPoint=3e-3, communicationStepSize=1e-3)
    b.step(3e-3, 1e-3)
    assert_near_block(outputs(inst), b, 1e-3)
    assert inst.messages == []


@pytest.mark.parametrize("name", list(OFF))
def test_an_attitude_off_so3_warns_falls_back_and_then_fails_as_the_block(native, name):
    """quad.R not a rotation: at initialisation and in the first step the block's one warning and its
    fallback outputs (at the desired attitude, not turning), from the second step on its NumericalError."""
    R, Om = OFF[name], np.array([0.3, 0.2, 0.1])
    inst, b = native(0.0), oracle(NAME, "numpy")
    for target in (inst, b):
        feed(target, HOVER + [1.0, 0.5, 0.0], R, Om)
    inst.fmu.exitInitializationMode()
    b.initialize(0.0)
    assert_near_block(outputs(inst), b)
    for target in (inst, b):
        feed(target, HOVER + [1.2, 0.4, 0.0], R, Om)
        target_step(target, 0.0, 1e-3)
    assert_near_block(outputs(inst), b, 1e-3)
    said = b.drain_warnings()
    assert warnings(inst) == said and len(said) == 1 and "quad.R is not a rotation" in said[0]
    with pytest.raises(NumericalError) as e:
        b.step(1e-3, 1e-3)
    assert fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=1e-3, communicationStepSize=1e-3)) == \
        f"{NAME}.do_step(t=0.001, h=0.001) failed: NumericalError: {e.value}"
    assert "(t = 0.002 s)" in str(e.value)


@pytest.mark.parametrize("err", [ROTATION_FLAG_TOL + 5e-13, MANIFOLD_TOL - 2e-15, 0.5 * MANIFOLD_TOL,
                                 MANIFOLD_TOL + 1e-13])
def test_an_attitude_at_the_tolerance_is_decided_as_the_block_decides(native, err):
    """Within the kernel's flagging margin the C model decides what numpy's manifold_problem decides for
    the block: a rotation (the law on quad.R as given, quietly) up to MANIFOLD_TOL, an error beyond."""
    inst, b = pair(native)
    started(inst), started(b)
    for target in (inst, b):
        feed(target, HOVER, scaled(2, err), np.array([0.3, 0.2, 0.1]))
    if err > MANIFOLD_TOL:
        with pytest.raises(NumericalError) as e:
            b.step(3e-3, 1e-3)
        assert fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=3e-3, communicationStepSize=1e-3)) \
            == f"{NAME}.do_step(t=0.003, h=0.001) failed: NumericalError: {e.value}"
        return
    inst.fmu.doStep(currentCommunicationPoint=3e-3, communicationStepSize=1e-3)
    b.step(3e-3, 1e-3)
    assert_near_block(outputs(inst), b, 1e-3)
    assert inst.messages == [] and b.drain_warnings() == []
    assert outputs(inst)["quad.f"] == pytest.approx(HOVER[2] * scaled(2, err)[2, 2], rel=1e-15)


# -- state -----------------------------------------------------------------------------------------------
def test_the_differentiator_memory_survives_a_state_round_trip(native, fmu_path, open_fmu):
    """Steps after a saved state (filter on, three samples in the memory), rerun from it in the same
    instance and in a second one that deserialized it: the same bytes; the block's after its own
    get_state/set_state, within TOL of them. The memory matters: a fresh instance started at the same
    inputs differs."""
    params = dict(tau_d=5e-3, k_R=0.7)
    inst, b = pair(native, **params)
    started(inst), started(b)
    saved, state = inst.fmu.getFMUstate(), b.get_state()

    def drive(target):
        out = []
        for k in range(3, 12):
            feed(target, HOVER + [np.sin(0.3 * k), 0.2, 0.0], expm_so3(np.array([0.01 * k, 0.0, 0.02])),
                 np.array([0.1, 0.0, -0.2]))
            target_step(target, k * 1e-3, 1e-3)
            out.append(outputs(target))
        return out
    first = assert_state_reruns(inst, saved, fmu_path, open_fmu, drive)
    want = drive(b)
    assert_near_block(first[-1], b, 1e-3, **params)
    b.set_state(state)
    assert drive(b) == want
    fresh, _ = pair(native, **params)
    assert drive(fresh) != first
