"""The scenario files of scenarios/, and a spy on the FMU calls a run makes."""
from __future__ import annotations

from pathlib import Path

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
SWEEP_FILES = sorted(SCENARIOS.glob("sweep_*.toml"))  # sweep files (docs/study.md), not scenarios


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
