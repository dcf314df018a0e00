"""Fixtures of the orchestrator tests (imported by tests/test_orchestrator_*.py).

`registered_fmus`: a folder with every FMU the registry knows, built once (the toy and plant
ones by conftest's fixtures, any other registered since by the same build, so the paper scenarios
start being tested the day their FMUs are registered). `quadload`: the CLI in process.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from conftest import build_fmus
from fmus.registry import FMUS

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SWEEP_FILES = sorted(SCENARIOS.glob("sweep_*.toml"))  # sweep files (docs/study.md), not scenarios


def scenario_files() -> list[Path]:
    """Every scenario file in scenarios/ (the sweep files there are not scenarios)."""
    return [p for p in sorted(SCENARIOS.glob("*.toml")) if p not in SWEEP_FILES]


@pytest.fixture(scope="session")
def registered_fmus(fmu_dir, toy_fmus, plant_fmus) -> Path:
    missing = [n for n in FMUS if not (fmu_dir / f"{n}.fmu").is_file()]
    if missing:
        build_fmus(fmu_dir, missing)
    return fmu_dir


@pytest.fixture
def quadload(capsys):
    """quadload(*argv) -> (exit status, stdout, stderr) of the CLI, run in this process."""
    from orchestrator.app.cli import main

    def run(*argv):
        capsys.readouterr()
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as e:  # argparse: --help, usage errors
            rc = e.code
        out, err = capsys.readouterr()
        return rc, out, err

    return run


@pytest.fixture
def scenario_file(tmp_path):
    """scenario_file(text, name="s") -> path of a scenario written into the test's folder."""
    def write(text: str, name: str = "s") -> Path:
        path = tmp_path / f"{name}.toml"
        path.write_text(textwrap.dedent(text))
        return path
    return write


class FmiCalls:
    """Counts FMU2Slave instantiate / freeInstance / doStep calls (monkeypatched on the class).

    While spied, the master steps in Python: its C loop calls the FMUs past fmpy, and
    tests/test_stepper.py holds that loop to the Python steps byte for byte."""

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


@pytest.fixture
def fmi_calls(monkeypatch) -> FmiCalls:
    return FmiCalls(monkeypatch)
