"""Fixtures of the whole suite: FMUs built once per session, instances of them freed after each test,
the command line in process, scenario files written into the test's folder."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from fmus.registry import FMUS

from support.build import CONTROLLERS, PLANTS, TOYS, build_fmus, opener


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def toy_fmus(fmu_dir) -> dict[str, Path]:
    return build_fmus(fmu_dir, TOYS)


@pytest.fixture(scope="session")
def plant_fmus(fmu_dir) -> dict[str, Path]:
    return build_fmus(fmu_dir, PLANTS)


@pytest.fixture(scope="session")
def controller_fmus(fmu_dir) -> dict[str, Path]:
    return build_fmus(fmu_dir, CONTROLLERS)


@pytest.fixture(scope="session")
def registered_fmus(fmu_dir, toy_fmus, plant_fmus) -> Path:
    """A folder with every FMU the registry knows, built once: the toy and plant ones by the fixtures
    above, any other registered since by the same build, so the paper scenarios are tested from the day
    their FMUs are registered."""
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


@pytest.fixture
def open_fmu(tmp_path):
    """open_fmu(path, name="a") -> Instance; all are freed after the test."""
    _open, opened = opener(tmp_path)
    yield _open
    for inst in reversed(opened):
        inst.close()


# The test process instantiates pythonfmu FMUs, whose binary reads freed memory at process exit
# (orchestrator/leave.py): once the session is over, leave the way the command line does, so the
# suite's exit status is pytest's and not that fault's.
_EXIT_STATUS = []


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    from orchestrator.leave import fmu_binaries_loaded, leave
    if _EXIT_STATUS and fmu_binaries_loaded():
        leave(_EXIT_STATUS[-1])
