"""FMU calling-sequence errors of the native FMUs (tests/fmus/test_fmu_adapter.py covers the python
flavour's). Each is an FMI error status with a logged message naming what was wrong, never a crash,
and the instance keeps working: fmi2Error for a call the FMU refuses, fmi2Discard for a step the
model rejects."""
from __future__ import annotations

import gc
import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error

STEP = 0.01


def failing(instance, call, *args):
    """(status, messages logged during the call) of a call that must fail."""
    seen = len(instance.messages)
    with pytest.raises(FMICallException) as e:
        call(*args)
    return e.value.status, [m for _, m in instance.messages[seen:]]


@pytest.mark.parametrize("call, args, says", [
    ("setReal", ([999], [1.0]), "no variable has value reference 999"),
    ("setInteger", ([999], [1]), "no variable has value reference 999"),
    ("setBoolean", ([999], [True]), "no variable has value reference 999"),
    ("setString", ([999], ["x"]), "no variable has value reference 999"),
    ("getInteger", ([999],), "no variable has value reference 999"),
    ("getBoolean", ([999],), "no variable has value reference 999"),
    ("getString", ([999],), "no variable has value reference 999"),
    ("setString", ([0], ["x"]), "is not of type String"),   # vr 0 is the Real fail_time
    ("setReal", ([1], [1.0]), "is not of type Real"),        # vr 1 is the String message
    ("getReal", ([1],), "is not of type Real"),
])
def test_unknown_or_mistyped_value_references_are_logged_errors(toy_fmus, open_fmu, call, args, says):
    f = open_fmu(toy_fmus["ToyFaulty"])
    status, said = failing(f, getattr(f.fmu, call), *args)
    assert status == fmi2Error and any(says in m for m in said), said
    gc.collect()
    f.init(fail_time=1.0)  # alive and unharmed
    f.fmu.doStep(0.0, 0.1)
    assert f.get("time") == pytest.approx(0.1)


@pytest.mark.parametrize("h", [0.0, -STEP, math.nan, math.inf])
def test_a_step_size_that_is_not_positive_and_finite_is_refused(toy_fmus, open_fmu, h):
    f = open_fmu(toy_fmus["ToyIntegrator"])
    f.init(gain=1.0)
    f.set(u=1.0)
    status, said = failing(f, f.fmu.doStep, 0.0, h)
    assert status == fmi2Error and said == [f"ToyIntegrator: do_step(t=0.0, h={h!r}) needs a finite time and a "
                                              "finite step size > 0"]
    assert f.get("x") == 0.0  # nothing happened, and the instance still steps
    f.fmu.doStep(0.0, STEP)
    assert f.get("x") == STEP


def test_do_step_after_terminate_is_refused(toy_fmus, open_fmu):
    f = open_fmu(toy_fmus["ToyIntegrator"])
    f.init()
    f.fmu.doStep(0.0, STEP)
    f.fmu.terminate()
    status, said = failing(f, f.fmu.doStep, STEP, STEP)
    assert status == fmi2Error and said == [f"ToyIntegrator: do_step(t={STEP!r}, h={STEP!r}) after fmi2Terminate"]
    assert f.get("steps") == 1  # values can still be read after fmi2Terminate


def test_a_plant_step_with_a_nan_input_fails_and_the_instance_refuses_to_go_on(plant_fmus, open_fmu):
    p = open_fmu(plant_fmus["Plant"])
    p.init(**{"init.load.x[3]": 2.0})
    p.set(**{"quad[1].f": math.nan})
    status, said = failing(p, p.fmu.doStep, 0.0, 1e-3)
    assert status == fmi2Discard and "NumericalError: Plant: input quad[j].f is not finite at t = 0.0" in said[0]
    status, said = failing(p, p.fmu.doStep, 1e-3, 1e-3)
    assert said == ["Plant: do_step after a failed step; restore a state or reset first"]
