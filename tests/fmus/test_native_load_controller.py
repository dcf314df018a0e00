"""The native LoadController FMU (components/native/models/load_controller.c around load_law.c) against
the Python block, the oracle: outputs, the rest command, every message, the FMU state.

Tolerance, per output group, relative to its scale (its largest |value| in the oracle; a group that
is zero there must be zero here): RTOL = 1e-12, tests/components/test_control_load_native.py's bound for
load_law.c against the numpy law (measured there: 2.2e-14). The C model computes J_inv and
P_pinv = P^T (P P^T)^-1 by its own elimination (linalg.c), the block by LAPACK: with
cond(P P^T) = 5.1 and cond(J_L) = 4.8 for the paper's values, each inverse is within ~cond * 6
roundings, below 1e-14 relative, which the law passes on to its outputs amplified at most by q_d's
derivatives (the factor RTOL's reasoning allows). A parameter set built wrong is far off: J_L's upper
entry taken for both (not symmetrized as PlantParams keeps it) by 2e-11 to 3.5e-10, a wrong P_pinv by O(1).
"""
from __future__ import annotations

import numpy as np
import pytest

from components.control.load_block import LoadController
from components.errors import NumericalError, ParameterError
from components.interface import mat, vec
from components.manifold import expm_so3

from support.native_oracle import assert_numpy_refused, assert_refused_alike, fmu_error, native_fixtures, oracle
from support.load_law import RTOL, SCENARIO_GAINS, random_inputs
from support.load_controller import N, STEP, worst

NAME = "LoadController"
OUT_NAMES = [v.name for v in LoadController(N).interface.of("output")]
# J_L with products of inertia, and asymmetric within params.py's 1e-9 (PlantParams keeps the symmetric part)
TILTED_J = {"J_L[1,2]": 0.05 + 2e-10, "J_L[2,1]": 0.05, "J_L[1,3]": -0.02, "J_L[3,1]": -0.02}


fmu_path, native = native_fixtures(NAME)


def block(kernel: str, **parameters) -> LoadController:
    return oracle(NAME, kernel, **parameters)


def outputs(inst) -> dict:
    return dict(zip(OUT_NAMES, inst.reals(OUT_NAMES)))


def oracle_outputs(b: LoadController) -> dict:
    return {k: b.get(k) for k in OUT_NAMES}


# -- numbers ---------------------------------------------------------------------------------------------
CASES = {"default": {}, "measured": {"accel_source": "measured"}, "scenario gains": SCENARIO_GAINS,
         "tilted J_L": TILTED_J}


@pytest.mark.parametrize("case", CASES)
def test_outputs_equal_the_blocks_on_random_inputs(native, case):
    """At initialisation (the start values: the load at rest on its reference), then 12 random states: each
    after a step or, for a feedthrough block, on the get that follows setting the inputs."""
    params = CASES[case]
    inst = native(**params)
    inst.fmu.exitInitializationMode()
    oracles = {"numpy": block("numpy", **params)}
    for b in oracles.values():
        b.initialize(0.0)
    results = {"numpy": []}

    def compare():
        got = outputs(inst)
        for kernel, b in oracles.items():
            results[kernel].append(worst(got, oracle_outputs(b)))
    compare()
    for k in range(12):
        inputs = random_inputs(np.random.default_rng(100 + k), N)
        inst.set_values(inputs)
        for b in oracles.values():
            b.writer(list(inputs))(list(inputs.values()))
        if k % 2:
            inst.fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
            for b in oracles.values():
                b.step(k * STEP, STEP)
        compare()
    assert max(results["numpy"]) <= RTOL, results["numpy"]
    assert inst.messages == []


def test_outputs_in_initialization_mode_are_the_initial_ones(native):
    """Inputs set in Initialization Mode: the outputs read there, and after exitInitializationMode, are
    the block's after initialize on those inputs."""
    inputs = random_inputs(np.random.default_rng(5), N)
    inst = native()
    inst.set_values(inputs)
    early = outputs(inst)
    inst.fmu.exitInitializationMode()
    assert outputs(inst) == early
    b = block("numpy", **inputs)
    b.initialize(0.0)
    assert worst(early, oracle_outputs(b)) <= RTOL


# -- the inputs' checks ------------------------------------------------------------------------------------
def started(native, stepped: bool, seed: int = 3):
    """The FMU and the block on the same valid inputs, initialised, and stepped once if `stepped` (a random
    state is no start: the start check is off)."""
    inputs = random_inputs(np.random.default_rng(seed), N)
    inst = native(start_check="off")
    inst.set_values(inputs)
    inst.fmu.exitInitializationMode()
    b = block("numpy", start_check="off", **inputs)
    b.initialize(0.0)
    if stepped:
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=STEP)
        b.step(0.0, STEP)
    assert inst.messages == [] and b.drain_warnings() == []
    return inst, b


def python_failure(b: LoadController, inputs: dict, t: float) -> str:
    for k, v in inputs.items():
        b.set(k, v)
    with pytest.raises(NumericalError) as e:
        b.step(t, STEP)
    return str(e.value)


@pytest.mark.parametrize("stepped", [False, True])
@pytest.mark.parametrize("name, value", [("load.v[2]", float("nan")), ("cable[3].omega[1]", float("inf")),
                                         ("ref.dddOmega[3]", -float("inf")), ("load.R[2,2]", float("nan"))])
def test_a_nan_or_inf_input_is_named_as_the_block_names_it(native, stepped, name, value):
    inst, b = started(native, stepped)
    t = STEP * stepped
    expected = python_failure(b, {name: value}, t)
    assert expected == f"LoadController: input {name} is {value}"
    inst.set_values({name: value})
    got = fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP))
    assert got == f"{NAME}.do_step(t={t!r}, h={STEP!r}) failed: NumericalError: {expected}"


def test_a_nan_input_at_initialisation_fails_it(native):
    inst = native()
    inst.set_values({"load.x[2]": float("nan")})
    b = block("numpy", **{"load.x[2]": float("nan")})
    with pytest.raises(NumericalError) as e:
        b.initialize(0.0)
    got = fmu_error(inst, inst.fmu.exitInitializationMode)
    assert got == f"{NAME}.exit_initialization_mode failed: NumericalError: {e.value}"


OFF_MANIFOLD = [
    dict(zip(vec("cable[2].q"), [0.0, 0.0, -1.01])),
    {"load.R[1,2]": 0.01},
    {"ref.R[3,3]": 0.0},
    {"ref.R[3,3]": 0.0, **dict(zip(mat("load.R"), np.diag([-1.0, 1.0, 1.0]).ravel()))},   # a reflection, first
    dict.fromkeys(vec("cable[4].q"), 0.0),
    dict(zip(mat("load.R"), (expm_so3(np.array([0.1, 0.2, -0.3])) * np.sqrt(1.0 + 1.5e-6)).ravel())),
]


@pytest.mark.parametrize("inputs", OFF_MANIFOLD, ids=range(len(OFF_MANIFOLD)))
def test_an_input_off_its_manifold_is_the_rest_command_then_an_error(native, inputs):
    """In the first step: the rest command and the block's warning, once; after it: the block's error."""
    inst, b = started(native, stepped=False)
    for k, v in inputs.items():
        b.set(k, v)
    b.step(0.0, STEP)
    warnings = b.drain_warnings()
    inst.set_values(inputs)
    inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=STEP)
    assert inst.messages == [(1, w) for w in warnings] and len(warnings) == 1
    assert worst(outputs(inst), oracle_outputs(b)) <= RTOL
    inst, b = started(native, stepped=True)
    expected = python_failure(b, inputs, STEP)
    inst.set_values(inputs)
    got = fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=STEP, communicationStepSize=STEP))
    assert got == f"{NAME}.do_step(t={STEP!r}, h={STEP!r}) failed: NumericalError: {expected}"


def test_connectors_at_zero_give_the_rest_command_and_the_warning_at_initialisation(native):
    """FMPy's SSP runner starts every connector at 0.0: load.R, ref.R and the cables are then no rotations
    and no unit vectors. The warning comes once (initialisation and the first step), the outputs are the
    rest command, equal to the block's."""
    zeros = dict.fromkeys((v.name for v in LoadController(N).interface.of("input")), 0.0)
    inst = native()
    inst.set_values(zeros)
    inst.fmu.exitInitializationMode()
    b = block("numpy", **zeros)
    b.initialize(0.0)
    warnings = b.drain_warnings()
    assert len(warnings) == 1 and inst.messages == [(1, warnings[0])]
    assert warnings[0].startswith("LoadController: load.R is not a rotation (max |R^T R - I| = 1, det = 0)")
    assert worst(outputs(inst), oracle_outputs(b)) <= RTOL
    inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=STEP)
    b.step(0.0, STEP)
    assert len(inst.messages) == 1 and b.drain_warnings() == []
    assert worst(outputs(inst), oracle_outputs(b)) <= RTOL


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning", "ignore:invalid value:RuntimeWarning")
def test_outputs_that_overflow_are_named_as_the_block_names_them(native):
    inst, b = started(native, stepped=True)
    expected = python_failure(b, {"load.x[1]": 1e150}, STEP)
    assert expected == "LoadController: ctrl.u is not finite"
    inst.set_values({"load.x[1]": 1e150})
    got = fmu_error(inst, lambda: inst.fmu.doStep(currentCommunicationPoint=STEP, communicationStepSize=STEP))
    assert got == f"{NAME}.do_step(t={STEP!r}, h={STEP!r}) failed: NumericalError: {expected}"


# -- the start check ------------------------------------------------------------------------------------------
def at_start(x=(0.0, 0.0, 5.0), yaw_d=0.0, x_d=(0.0, 0.0, 5.0)) -> dict:
    """The inputs of a start: the load at rest at x, level, cables vertical; the reference at rest at x_d
    heading yaw_d (a circle entered at (r, 0) with the tangent heading: yaw_d = 90 degrees)."""
    c, s = np.cos(yaw_d), np.sin(yaw_d)
    R_d = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    d = dict(zip(vec("load.x"), x))
    d.update(zip(vec("ref.x"), x_d))
    d.update(zip(mat("ref.R"), R_d.ravel().tolist()))
    return d


def judged_alike(native, inputs: dict, **parameters) -> list[str]:
    """Initialise the FMU and the block on the same start: the same warnings (returned), or the same error."""
    inst = native(**parameters)
    inst.set_values(inputs)
    b = block("numpy", **parameters, **inputs)
    try:
        b.initialize(0.0)
    except ParameterError as e:
        assert fmu_error(inst, inst.fmu.exitInitializationMode) == \
            f"{NAME}.exit_initialization_mode failed: ParameterError: {e}"
        return [str(e)]
    inst.fmu.exitInitializationMode()
    said = b.drain_warnings()
    assert inst.messages == [(1, w) for w in said]
    return said


START_TAIL = ' (start_check = "error" makes this an error, "off" silences it)'


USER_GAINS = dict(k_x=20.0, k_v=20.0, k_R=20.0, k_Omega=20.0)        # the others default


def test_a_start_turned_90_degrees_from_the_reference_warns_with_the_figure_and_both_fixes(native):
    """The user's circle start: the cables are asked for 6.64 N each (their 4.91 N of hover and the moment
    k_R e_R = 20 N m of the 90 degree turn), within the tension limit; the angle is not."""
    said = judged_alike(native, at_start(yaw_d=np.pi / 2), **USER_GAINS)
    assert said == ["LoadController: the start is far from the reference: its attitude is 90 degrees from the "
                    "reference's (start_check.angle = 30.0 degrees). Fixes: heading = \"fixed\" in the Reference, "
                    "with yaw = 0 (the load's heading); or a smooth start (ramp_time > 0), from which heading = "
                    "\"auto\" turns from ramp_from_yaw = 0" + START_TAIL]


def test_the_papers_abrupt_start_warns_of_the_distance_and_the_cable_force(native):
    """The paper's start, 3.37 m from its reference (here at rest), with paper_nominal's gains:
    F~ = m_L (-k_x e_x + g e3) = [-60, 68, 119.6] N, 150.9 N shared by four cables, of which the allocation
    asks cable 4 for 41.4 N; in hover each carries m_L g / 4 = 4.905 N."""
    gains = dict(k_x=20.0, k_v=20.0, k_R=20.0, k_Omega=20.0, k_q=900.0, k_omega=60.0)
    said = judged_alike(native, at_start(x=(1.5, 2.5, 2.5), x_d=(0.0, 4.2, 5.0)), **gains)
    assert said == ["LoadController: the start is far from the reference: the load is 3.37 m from the reference's "
                    "start position (start_check.distance = 0.5 m); cable 4 is asked for 41.4 N against 4.91 N in "
                    "hover (start_check.tension = 1.0). Fixes: a smooth start from the load in the Reference: "
                    "ramp_time > 0, ramp_from_point = true, ramp_from = [1.5, 2.5, 2.5]" + START_TAIL]


@pytest.mark.parametrize("inputs, parameters", [
    (at_start(x=(0.0, 0.3, 5.0), yaw_d=np.radians(29.0)), USER_GAINS),              # within the limits
    (at_start(yaw_d=np.pi / 2), {"start_check": "off"}),
    (at_start(yaw_d=np.pi / 2), {"start_check.angle": 91.0, **USER_GAINS}),
    (at_start(x=(0.0, 0.0, 4.0)), {"start_check.distance": 1.5, "start_check.tension": 1e3}),
])
def test_a_start_within_its_limits_or_with_the_check_off_is_silent(native, inputs, parameters):
    assert judged_alike(native, inputs, **parameters) == []


def test_start_check_error_fails_initialisation_naming_the_parameter(native):
    said = judged_alike(native, at_start(yaw_d=-np.pi / 2), start_check="error", **USER_GAINS)
    assert said == ["parameter 'start_check': the start is far from the reference: its attitude is 90 degrees from "
                    "the reference's (start_check.angle = 30.0 degrees). Fixes: heading = \"fixed\" in the "
                    "Reference, with yaw = 0 (the load's heading); or a smooth start (ramp_time > 0), from which "
                    "heading = \"auto\" turns from ramp_from_yaw = 0 (start_check = \"warn\" makes this a warning, "
                    "\"off\" silences it)"]


def test_connectors_at_zero_are_not_judged_as_a_start(native):
    """The rest command is out then (its warning says why); the start check waits for nothing."""
    zeros = dict.fromkeys((v.name for v in LoadController(N).interface.of("input")), 0.0)
    said = judged_alike(native, zeros)
    assert len(said) == 1 and "before the first step completed" in said[0]


# -- parameters ------------------------------------------------------------------------------------------
NAN, INF = float("nan"), float("inf")
BAD_PARAMETERS = [
    dict(m_L=NAN), dict(m_L=-1.0), dict(g=-1e-300), dict(L=0.0), dict(m_Q=INF), {"J_L[2,3]": NAN},
    {"J_L[1,2]": 0.1}, {"J_L[1,1]": -1.0}, {"attach[2].r[3]": INF},
    {f"attach[{j}].r[{i}]": 0.0 for j in range(1, N + 1) for i in (1, 2)},       # all on the z axis: rank 3
    dict(k_q=0.0), dict(k_omega=NAN), dict(k_x=-INF), dict(accel_source="Model"), dict(accel_source="it's"),
    dict(accel_source="a\"b'c\t\u00e9\u00a0"), dict(kernel="fortran"), dict(kernel=""),
    dict(m_L=NAN, k_q=0.0, kernel="fortran"), dict(m_Q=-1.0, **{"J_L[3,3]": NAN}),
    dict(start_check="loud"), {"start_check.distance": 0.0}, {"start_check.angle": NAN},
    {"start_check.tension": -1.0}, {"start_check": "Warn", "start_check.angle": INF},
]


@pytest.mark.parametrize("params", BAD_PARAMETERS, ids=range(len(BAD_PARAMETERS)))
def test_a_bad_parameter_fails_initialisation_with_the_blocks_message(native, params):
    assert_refused_alike(NAME, native(**params), params)


def test_a_failed_initialisation_logs_every_parameter_problem_after_the_first(native):
    """The failure names the first problem (the block's error); each further one follows as an fmi2Error
    line of the same wording, in model_validate's order."""
    params = {"m_L": -2.0, "k_q": 0.0, "accel_source": "modle", "start_check.angle": NAN}
    inst = native(**params)
    inst.messages.clear()
    with pytest.raises(Exception):
        inst.fmu.exitInitializationMode()
    b = block("numpy", **params)
    with pytest.raises(ParameterError) as first:
        b.initialize(0.0)
    failed = f"{NAME}.exit_initialization_mode failed: ParameterError: "
    assert inst.messages == [(3, failed + text) for text in (
        str(first.value),
        "parameter 'k_q': gains must be finite and > 0, got 0.0",
        "parameter 'accel_source': unknown 'modle'; allowed: model, measured",
        "parameter 'start_check.angle': must be a finite number > 0, got nan")]
    assert str(first.value) == "parameter 'm_L': must be a finite number > 0, got -2.0"


def test_the_numpy_kernel_is_refused_with_the_way_to_it(native):
    assert_numpy_refused(NAME, native(kernel="numpy"))


# -- state -----------------------------------------------------------------------------------------------
def test_a_restored_state_reruns_exactly(native, fmu_path, open_fmu):
    """The outputs of 5 steps after a saved state, rerun from it in the same instance and in a second one
    that deserialized it, are the same bytes. The state saved before the first step keeps the block's
    leniency: an input off its manifold is the rest command there (with the warning), an error after it."""
    inst, _ = started(native, stepped=False)
    before_first = inst.fmu.getFMUstate()
    steps = [random_inputs(np.random.default_rng(200 + k), N) for k in range(5)]

    def run(target):
        got = []
        for k, inputs in enumerate(steps):
            target.set_values(inputs)
            target.fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
            got.append(target.reals(OUT_NAMES))
        return got

    def off_manifold_step(t):
        inst.set_values({"cable[1].q[3]": 0.0})
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
    first = run(inst)
    after = inst.fmu.getFMUstate()
    assert "cable[1].q is not a unit vector" in fmu_error(inst, lambda: off_manifold_step(5 * STEP))
    inst.fmu.setFMUstate(before_first)
    assert run(inst) == first
    inst.fmu.setFMUstate(after)
    assert "cable[1].q is not a unit vector" in fmu_error(inst, lambda: off_manifold_step(5 * STEP))
    inst.fmu.setFMUstate(before_first)
    inst.messages.clear()
    off_manifold_step(0.0)
    (status, text), = inst.messages                # a warning, and the step is the rest command's
    assert status == 1 and text.startswith("LoadController: cable[1].q is not a unit vector (norm ")
    assert "before the first step completed" in text
    serialized = inst.fmu.serializeFMUstate(before_first)
    for state in (before_first, after):
        inst.fmu.freeFMUstate(state)
    twin = open_fmu(fmu_path, "twin")       # fmpy's logger proxy: the messages go to the last instance from now on
    twin.fmu.setFMUstate(twin.fmu.deSerializeFMUstate(serialized))
    assert run(twin) == first
