"""Fault injection at every FMI call the master makes (orchestrator/testing/faults.py wraps FMPy's
FMU2Slave): the run reports which instance and call failed, frees every instance, keeps what was
recorded (a prefix of the fault-free CSV), says "failed" in summary.json and exits with status 1.
A Python exception inside an FMU's do_step is an FMI status, not a crashed host (ToyFaulty)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from orchestrator.testing.faults import CALLS, Fault, inject

from support.build import ROOT
from support.scenarios import SCENARIOS

LOOP = SCENARIOS / "toy_loop.toml"  # integrator -> gain -> integrator, 0.01 s steps
SHORT = ["--set", "stop_time=0.05"]

# (instance, FMI call, which call of that instance fails, status, instances then terminated).
# Between them every call the master makes on toy_loop and toy_fault: instantiation, start values,
# set-up, both ends of initialisation, initial outputs, inputs and outputs while stepping, the step,
# termination. The order is integrator -> gain; an instance is terminated if it left initialisation
# and did not return error or fatal since (FMI forbids fmi2Terminate then).
FAULTS = [
    ("gain", "fmi2Instantiate", 1, "error", []),
    ("integrator", "fmi2Instantiate", 1, "error", []),
    ("integrator", "fmi2SetReal", 1, "error", []),        # parameter start values
    ("gain", "fmi2SetBoolean", 1, "fatal", []),           # input start value
    ("integrator", "fmi2SetupExperiment", 1, "error", []),
    ("gain", "fmi2EnterInitializationMode", 1, "error", []),
    ("integrator", "fmi2ExitInitializationMode", 1, "fatal", []),
    ("gain", "fmi2ExitInitializationMode", 1, "error", ["integrator"]),
    ("gain", "fmi2GetReal", 1, "error", ["integrator"]),  # initial outputs
    ("gain", "fmi2SetReal", 3, "fatal", ["integrator"]),  # inputs of the first step
    ("integrator", "fmi2GetInteger", 3, "error", ["gain"]),  # outputs after the 2nd step
    ("integrator", "fmi2DoStep", 3, "discard", ["gain", "integrator"]),
    ("gain", "fmi2DoStep", 2, "error", ["integrator"]),
    ("integrator", "fmi2DoStep", 5, "fatal", ["gain"]),
    ("gain", "fmi2Terminate", 1, "error", ["integrator"]),
    ("integrator", "fmi2Terminate", 1, "fatal", ["gain"]),
]
AFTER_INITIALISATION = FAULTS.index(("gain", "fmi2SetReal", 3, "fatal", ["integrator"]))


class Lifecycle:
    """Every FMU library loaded and instance created, and what freed them (spies on FMU2Slave)."""

    def __init__(self, monkeypatch):
        from fmpy.fmi2 import FMU2Slave
        self.loaded, self.instantiated, self.instances_freed, self.libraries_freed = [], [], [], []
        self.terminated = []
        init, instantiate, free, unload, terminate = (FMU2Slave.__init__, FMU2Slave.instantiate,
                                                      FMU2Slave.freeInstance, FMU2Slave.freeLibrary,
                                                      FMU2Slave.terminate)

        def spy(original, log, after=True):
            def call(fmu, *args, **kwargs):
                if not after:
                    log.append(fmu.instanceName)
                result = original(fmu, *args, **kwargs)
                if after:
                    log.append(fmu.instanceName)
                return result
            return call

        def loaded(fmu, *args, **kwargs):
            init(fmu, *args, **kwargs)
            self.loaded.append(fmu.instanceName)

        monkeypatch.setattr(FMU2Slave, "__init__", loaded)
        monkeypatch.setattr(FMU2Slave, "instantiate", spy(instantiate, self.instantiated))
        monkeypatch.setattr(FMU2Slave, "freeInstance", spy(free, self.instances_freed, after=False))
        monkeypatch.setattr(FMU2Slave, "freeLibrary", spy(unload, self.libraries_freed, after=False))
        monkeypatch.setattr(FMU2Slave, "terminate", spy(terminate, self.terminated))

    def check_all_freed(self):
        assert sorted(self.instances_freed) == sorted(self.instantiated)  # each instance, once
        assert sorted(self.libraries_freed) == sorted(self.loaded)  # and each library, even if never instantiated


@pytest.fixture
def lifecycle(monkeypatch):
    return Lifecycle(monkeypatch)


@pytest.fixture(scope="module")
def clean_loop(registered_fmus, tmp_path_factory):
    """The fault-free run's CSV, to compare with what a failed run kept."""
    from orchestrator.run import run_scenario
    r = run_scenario(LOOP, tmp_path_factory.mktemp("clean") / "loop", ["stop_time=0.05"], "fmu", registered_fmus)
    assert r.status == "ok"
    return r.csv.read_bytes()


@pytest.mark.parametrize("k", range(len(FAULTS)), ids=[f"{i}.{c}:{n}={s}" for i, c, n, s, _ in FAULTS])
def test_a_failing_fmi_call_is_reported_and_everything_is_freed(tmp_path, registered_fmus, quadload, lifecycle,
                                                                 clean_loop, k):
    instance, call, nth, status, terminated = FAULTS[k]
    out = tmp_path / "run"
    with inject(Fault(call, instance, nth, status)) as faults:
        rc, stdout, stderr = quadload("run", LOOP, "--fmus", registered_fmus, "--out", out, *SHORT)
    assert faults.fired == [(instance, call, nth)]
    assert rc == 1 and stdout == "" and "Traceback" not in stderr
    headline, details, recorded = stderr.strip().splitlines()[-3:]
    what = "failed: Exception: Failed to instantiate model" if call == "fmi2Instantiate" else f"returned {status}"
    assert headline.startswith(f"quadload: run failed: instance '{instance}' failed in ") and "fmi2" not in headline
    assert details.startswith(f"  details: instance '{instance}': {call} {what}"), details
    assert (" at t = " in details) == (call != "fmi2Instantiate")  # instantiation has no time yet
    assert recorded == f"  what was recorded is in {out}"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"].startswith(f"instance '{instance}': {call} ")
    lifecycle.check_all_freed()
    if k >= AFTER_INITIALISATION:  # what was recorded up to the failure is there, as the fault-free run wrote it
        kept = (out / "results.csv").read_bytes()
        assert kept.count(b"\n") >= 2 and clean_loop.startswith(kept)
        assert (kept == clean_loop) == (call == "fmi2Terminate")
    else:  # failed before the first sample: no rows to keep (results.csv starts after initialisation)
        assert not (out / "results.csv").exists()
    assert sorted(lifecycle.terminated) == sorted(terminated)


def test_every_fmi_call_with_a_status_is_injected_above():
    used = {c for _, c, _, _, _ in FAULTS} | {"fmi2SetString"}  # toy_fault below
    never_called = {f"fmi2Get{t}" for t in ("Boolean", "String")} | {"fmi2SetInteger"}  # no such variable read/set
    assert used | never_called == set(CALLS)


def test_a_failing_set_string_is_reported_too(tmp_path, registered_fmus, quadload, lifecycle):
    with inject(Fault("fmi2SetString", "faulty")):
        rc, _, err = quadload("run", SCENARIOS / "toy_fault.toml", "--fmus", registered_fmus, "--out", tmp_path / "s")
    assert rc == 1 and "instance 'faulty': fmi2SetString returned error at t = 0.0 s" in err
    lifecycle.check_all_freed()


def test_fault_specs_parse_and_bad_ones_are_refused():
    assert Fault.parse("plant.fmi2DoStep:3=discard") == Fault("fmi2DoStep", "plant", 3, "discard")
    assert Fault.parse("*.doStep") == Fault("fmi2DoStep", "*", 1, "error")
    for bad in ("plant", "plant.fmi2Nope", "plant.doStep=ok", "plant.doStep:0"):
        with pytest.raises(ValueError):
            Fault.parse(bad)


def _cli(*args, env=None):
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})})


def test_through_the_command_line_in_a_fresh_process(tmp_path, registered_fmus):
    """python -m orchestrator.testing.faults ... run: the real CLI, its exit status and its files."""
    out = tmp_path / "hover"
    r = _cli("orchestrator.testing.faults", "--fault", "plant.fmi2DoStep:4=error", "run", SCENARIOS / "plant_hover.toml",
             "--fmus", registered_fmus, "--out", out, "--set", "stop_time=0.01")
    assert r.returncode == 1, r.stderr
    assert r.stderr.strip().splitlines()[-3:] == [
        "quadload: run failed: instance 'plant' failed in a step at t = 0.003 s, giving no reason",
        "  details: instance 'plant': fmi2DoStep returned error at t = 0.003 s", f"  what was recorded is in {out}"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["metrics"]["instances"]["plant"]["steps"] == 3
    assert (out / "results.csv").read_text().count("\n") == 1 + 1  # header and t = 0 (recorded every 0.01 s)


def test_a_python_exception_in_an_fmu_is_a_status_not_a_crash(tmp_path, registered_fmus):
    """ToyFaulty raises inside do_step: pythonfmu turns it into fmi2Discard, the host process lives on,
    reports it and exits with 1 (not a signal, not a traceback)."""
    out = tmp_path / "fault"
    r = _cli("orchestrator", "run", SCENARIOS / "toy_fault.toml", "--fmus", registered_fmus, "--out", out)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert ("quadload: run failed: instance 'faulty' failed at t = 1.0 s: injected fault at t = 1.0\n  details: "
            "instance 'faulty': fmi2DoStep returned discard at t = 1.0 s: ToyFaulty.do_step(t=1.0, h=0.1) failed: "
            "RuntimeError: injected fault at t = 1.0") in r.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "failed"
