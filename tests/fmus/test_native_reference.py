"""The native Reference FMU (components/native/models/reference.c around trajectory.c) against the Python
block, the oracle: the published trajectory, every parameter message, the FMU state.

Against the block (Trajectory.evaluate): tests/components/test_reference.py's bound, TOL units of rounding
times each output's scale, for the same reason as there (libm, summation order).
"""
from __future__ import annotations

import numpy as np
import pytest

from components.control.reference import Reference
from components.errors import ParameterError
from support.native_oracle import (assert_numpy_refused, assert_refused_alike, assert_state_reruns, fmu_error,
                                   native_fixtures, oracle)
from support.reference import GROUPS, TOL, U, random_trajectory, scales

NAME = "Reference"
OUT_NAMES = [v.name for v in Reference.interface.of("output")]


fmu_path, native = native_fixtures(NAME)


def block(kernel: str, **parameters) -> Reference:
    return oracle(NAME, kernel, **parameters)


def grouped(values: list[float]) -> np.ndarray:
    """The outputs as test_reference's GROUPS (R padded to 9 like the others)."""
    at, out = dict(zip(OUT_NAMES, values)), []
    for _, names in GROUPS:
        out.append([at[x] for x in names] + [0.0] * (9 - len(names)))
    return np.array(out)


def schedule(rng, ramp_time: float) -> list[tuple[float, float]]:
    """(t, h) of 30 steps from t = -0.5 across the smooth start and 10 s beyond, with uneven step sizes."""
    times = np.concatenate([[-0.5, 0.0, ramp_time], np.sort(rng.uniform(-0.5, ramp_time + 10.0, 27))])
    times = np.unique(times)
    return [(float(t), float(t1 - t)) for t, t1 in zip(times, times[1:])]


def published(inst, block, t0: float, times) -> tuple[np.ndarray, np.ndarray]:
    """The FMU's and the block's outputs (grouped) at t0, then at each of `times` (increasing, > t0) as
    the end of a step from the one before."""
    got, ref = [grouped(inst.reals(OUT_NAMES))], [grouped([block.get(x) for x in OUT_NAMES])]
    for t, t1 in zip([t0, *times], times):
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t1 - t)
        block.step(t, t1 - t)
        got.append(grouped(inst.reals(OUT_NAMES)))
        ref.append(grouped([block.get(x) for x in OUT_NAMES]))
    return np.array(got), np.array(ref)


@pytest.mark.parametrize("seeds", [range(100), pytest.param(range(100, 300), marks=pytest.mark.slow)],
                         ids=["seeds 0-99", "seeds 100-299"])
def test_native_matches_numpy_on_random_trajectories(native, seeds):
    """Seeded trajectories, each at t <= 0, at and just before the end of the ramp, 1000 s, and 100
    random times up to 10 s after the ramp; a refused trajectory raises the same error on both.
    Refused: some, fewer than one in five (the seeds draw a bad parameter about one time in ten)."""
    worst, refused = 0.0, 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        params = random_trajectory(rng)
        T = params["ramp_time"]
        times = np.unique(np.concatenate([[-1.0, 0.0, T, T * (1 - 1e-12), 1e3], rng.uniform(-0.5, T + 10.0, 100)]))
        inst, b = native(float(times[0]), **params), block("numpy", **params)
        try:
            b.initialize(float(times[0]))
        except ParameterError as e:
            assert fmu_error(inst, inst.fmu.exitInitializationMode) == \
                f"{NAME}.exit_initialization_mode failed: ParameterError: {e}"
            refused += 1
            continue
        inst.fmu.exitInitializationMode()
        got, ref = published(inst, b, float(times[0]), [float(t) for t in times[1:]])
        d = np.max(np.abs(got - ref), axis=(0, 2)) / scales(params, ref) / U
        worst = max(worst, float(np.max(d)))
        inst.fmu.terminate()
    assert 0 < refused < len(seeds) / 5
    assert worst <= TOL, worst


@pytest.mark.parametrize("seed", range(0, 120, 10))
def test_published_trajectories_equal_the_blocks(native, seed):
    """Seeds seed .. seed + 9 of random trajectories (every kind and heading, smooth starts from a point or
    not), published at the start time and after each of ~30 steps: within TOL U of each output's scale of
    the block's. A refused trajectory is refused alike."""
    worst = 0.0
    for s in range(seed, seed + 10):
        rng = np.random.default_rng(s)
        params = random_trajectory(rng)
        steps = schedule(rng, params["ramp_time"])
        t0 = steps[0][0]
        inst = native(t0, **params)
        oracles = {"numpy": block("numpy", **params)}
        try:
            for b in oracles.values():
                b.initialize(t0)
        except ParameterError as e:
            assert fmu_error(inst, inst.fmu.exitInitializationMode) == \
                f"{NAME}.exit_initialization_mode failed: ParameterError: {e}"
            continue
        inst.fmu.exitInitializationMode()
        got, ref = [inst.reals(OUT_NAMES)], {k: [[b.get(x) for x in OUT_NAMES]] for k, b in oracles.items()}
        for t, h in steps:
            inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            got.append(inst.reals(OUT_NAMES))
            for k, b in oracles.items():
                b.step(t, h)
                ref[k].append([b.get(x) for x in OUT_NAMES])
        g = np.array([grouped(v) for v in got])
        r = np.array([grouped(v) for v in ref["numpy"]])
        worst = max(worst, float(np.max(np.max(np.abs(g - r), axis=(0, 2)) / scales(params, r) / U)))
        assert inst.messages == []
    assert worst <= TOL, worst


def test_outputs_in_initialization_mode_are_those_at_the_start_time(native):
    params = {"trajectory": "circle", "radius": 2.0, "speed": -1.5, "ramp_time": 1.0, "ramp_from_point": True,
              "ramp_from[1]": 0.3, "ramp_from[2]": -0.2, "ramp_from[3]": 1.0, "yaw": 0.4}
    inst = native(0.25, **params)
    early = inst.reals(OUT_NAMES)
    inst.fmu.exitInitializationMode()
    assert inst.reals(OUT_NAMES) == early
    b = block("native", **params)
    b.initialize(0.25)
    assert early == [b.get(x) for x in OUT_NAMES]
    assert early[:3] != [0.3, -0.2, 1.0]       # 0.25 s into the smooth start: on its way from ramp_from


# -- parameters ------------------------------------------------------------------------------------------
NAN, INF = float("nan"), float("inf")
BAD_PARAMETERS = [
    dict(trajectory="spiral"), dict(trajectory="it's"), dict(trajectory="Circle\t\u00e9\u2028"), dict(heading="north"),
    dict(trajectory="circle", radius=0.0), dict(trajectory="circle", radius=-1e-9), dict(ramp_time=-1.0),
    dict(ramp_time=NAN), {"center[2]": INF}, {"direction[3]": NAN}, dict(radius=NAN), dict(speed=-INF), dict(yaw=NAN),
    {"trajectory": "line", "direction[1]": 0.0},
    dict(trajectory="hover", heading="tangent"),
    {"trajectory": "line", "direction[1]": 0.0, "direction[3]": 2.0, "heading": "tangent"},
    {"trajectory": "line", "direction[1]": 1e-10, "direction[2]": -0.0, "direction[3]": 1.0, "heading": "tangent"},
    {"ramp_from_point": True, "ramp_from[3]": NAN},
    dict(kernel="fortran"), dict(kernel=""),
    dict(speed=NAN, yaw=INF, trajectory="x"), dict(trajectory="x", kernel="fortran"),
    {"trajectory": "line", "direction[1]": 0.0, "direction[2]": 0.0, "direction[3]": 0.0, "heading": "tangent"},
]


@pytest.mark.parametrize("params", BAD_PARAMETERS, ids=range(len(BAD_PARAMETERS)))
def test_a_bad_parameter_fails_initialisation_with_the_blocks_message(native, params):
    assert_refused_alike(NAME, native(**params), params)


def test_a_ramp_from_point_not_asked_for_is_not_checked(native):
    inst = native(**{"ramp_from_point": False, "ramp_from[3]": NAN, "ramp_time": 1.0})
    inst.fmu.exitInitializationMode()
    b = block("native", **{"ramp_from[3]": NAN, "ramp_time": 1.0})
    b.initialize(0.0)
    assert inst.reals(OUT_NAMES) == [b.get(x) for x in OUT_NAMES]


def test_the_numpy_kernel_is_refused_with_the_way_to_it(native):
    assert_numpy_refused(NAME, native(kernel="numpy"))


# -- state -----------------------------------------------------------------------------------------------
def test_a_restored_state_reruns_exactly(native, fmu_path, open_fmu):
    """Steps after a saved state, rerun from it in the same instance and in a second one that deserialized
    it: the same bytes, the clock included (each step publishes at t + h)."""
    inst = native(0.0, trajectory="paper", ramp_time=2.0, **{"ramp_from_point": True, "ramp_from[2]": 1.0})
    inst.fmu.exitInitializationMode()
    for k in range(3):
        inst.fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
    saved = inst.fmu.getFMUstate()

    def run(target):
        out = []
        for k in range(3, 8):
            target.fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
            out.append(target.reals(OUT_NAMES))
        return out
    first = assert_state_reruns(inst, saved, fmu_path, open_fmu, run)
    assert len({tuple(x) for x in first}) == 5          # the trajectory moved
