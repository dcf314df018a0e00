"""Fixtures of the animation, report and browser tests: a 5 s run of the paper's nominal case on the
direct backend, its animation and its report, each made once per session by the command line.

Each test module imports these fixtures, which makes each module's copy a fixture of its own (pytest
would make the run three times): what they make is kept here, in the one module object, instead."""
from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

from orchestrator_fixtures import SCENARIOS

PAPER_SECONDS = 5.0
_MADE: dict[str, object] = {}


def _once(name: str, make):
    if name not in _MADE:
        _MADE[name] = make()
    return _MADE[name]


def cli(*argv) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `quadload ARGV` run in this process."""
    from orchestrator.app.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory) -> Path:
    def make():
        from orchestrator.run import run_scenario
        folder = tmp_path_factory.mktemp("paper5") / "run"
        r = run_scenario(SCENARIOS / "paper_nominal.toml", folder, [f"stop_time={PAPER_SECONDS}"], "direct")
        assert r.status == "ok", r.error
        return r.folder
    return _once("run", make)


@pytest.fixture(scope="session")
def paper_animation(paper_run) -> tuple[Path, str]:
    """(the GIF `quadload animate RUN` wrote with its defaults, what it printed)."""
    def make():
        rc, out, err = cli("animate", paper_run)
        assert rc == 0, err
        return paper_run / "animation.gif", out
    return _once("animation", make)


@pytest.fixture(scope="session")
def paper_report(paper_run, paper_animation) -> tuple[Path, str]:
    """(RUN/report.html as `quadload report RUN` wrote it, what it printed); it reuses the animation."""
    def make():
        rc, out, err = cli("report", paper_run)
        assert rc == 0, err
        return paper_run / "report.html", out
    return _once("report", make)
