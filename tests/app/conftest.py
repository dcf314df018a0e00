"""Fixtures of the animation, report and browser tests: a run of the paper's nominal case on the
direct backend, its animation and its report, each made once per session by the command line."""
from __future__ import annotations

from pathlib import Path

import pytest

from support.report import PAPER_SECONDS, cli
from support.scenarios import SCENARIOS


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory) -> Path:
    from orchestrator.run import run_scenario
    folder = tmp_path_factory.mktemp("paper5") / "run"
    r = run_scenario(SCENARIOS / "paper_nominal.toml", folder, [f"stop_time={PAPER_SECONDS}"], "direct")
    assert r.status == "ok", r.error
    return r.folder


@pytest.fixture(scope="session")
def paper_animation(paper_run) -> tuple[Path, str]:
    """(the GIF `quadload animate RUN` wrote with its defaults, what it printed)."""
    rc, out, err = cli("animate", paper_run)
    assert rc == 0, err
    return paper_run / "animation.gif", out


@pytest.fixture(scope="session")
def paper_report(paper_run, paper_animation) -> tuple[Path, str]:
    """(RUN/report.html as `quadload report RUN` wrote it, what it printed); it reuses the animation."""
    rc, out, err = cli("report", paper_run)
    assert rc == 0, err
    return paper_run / "report.html", out
