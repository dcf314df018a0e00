"""The scenario files of scenarios/, and a spy on the FMU calls a run makes."""
from __future__ import annotations

from pathlib import Path

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
SWEEP_FILES = sorted(SCENARIOS.glob("sweep_*.toml"))  # sweep files (docs/study.md), not scenarios


# Toy scenarios more than one test module runs, in the indentation the scenario texts of the tests
# have (dedented when written): a test appends its own tables after them, or prepends top-level keys.
LOOP = """
    stop_time = 1.0
    step = 0.01
    [instances.integrator]
    model = "ToyIntegrator"
    [instances.gain]
    model = "ToyGain"
    inputs = { enabled = true }
    [connections]
    "gain.u" = "integrator.x"
    "integrator.u" = "gain.y"
    """
RAMP_INTO_GAIN = """
    stop_time = 1.0
    step = 0.1
    [instances.ramp]
    model = "ToyIntegrator"
    inputs = { u = 1.0 }
    [instances.gain]
    model = "ToyGain"
    inputs = { enabled = true }
    [connections]
    "gain.u" = "ramp.x"
    """

# scenarios/plant_hover.toml's plant: the hover thrust on each quadrotor, the load at rest at 1 m
HOVERING_PLANT = """
    [instances.plant]
    model = "Plant"
    [instances.plant.parameters]
    "init.load.x" = [0.0, 0.0, 1.0]
    "init.cable[*].l" = 1.0004905
    [instances.plant.inputs]
    "quad[*].f" = 12.31155
    "quad[*].M[*]" = 0.0
    "dist.*" = 0.0
    """


def scenario_files() -> list[Path]:
    """Every scenario file in scenarios/ (the sweep files there are not scenarios)."""
    return [p for p in sorted(SCENARIOS.glob("*.toml")) if p not in SWEEP_FILES]


class FmiCalls:
    """Counts FMU2Slave instantiate / freeInstance / doStep calls (monkeypatched on the class).

    While spied, the master steps in Python: its C loop calls the FMUs past fmpy, and
    tests/orchestrator/test_stepper.py holds that loop to the Python steps byte for byte."""

    def __init__(self, monkeypatch):
        from fmpy.fmi2 import FMU2Slave

        import orchestrator.algorithm
        monkeypatch.setattr(orchestrator.algorithm, "COMPILED", False)
        self.instantiated, self.freed, self.steps = [], [], []
        for name, log in (("instantiate", self.instantiated), ("freeInstance", self.freed)):
            original = getattr(FMU2Slave, name)
            monkeypatch.setattr(FMU2Slave, name, self._spy(original, log, lambda fmu, *a, **k: fmu.instanceName))
        monkeypatch.setattr(FMU2Slave, "doStep", self._spy(FMU2Slave.doStep, self.steps,
                                                           lambda fmu, t, h, *a: (fmu.instanceName, t, h)))

    @staticmethod
    def _spy(original, log, entry):
        def call(fmu, *args, **kwargs):
            result = original(fmu, *args, **kwargs)
            log.append(entry(fmu, *args, **kwargs))
            return result
        return call
