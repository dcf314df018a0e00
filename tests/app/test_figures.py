"""A run's folder gets the paper's figures (PNG), for the signals that were recorded."""
from __future__ import annotations

import sys

from orchestrator.app.figures import paper_figures
from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS


def test_paper_figures_are_written_for_the_recorded_signals(tmp_path, registered_fmus):
    r = run_scenario(SCENARIOS / "paper_nominal.toml", tmp_path / "run", ["stop_time=0.1"], "direct", registered_fmus)
    assert r.status == "ok", r.error
    names = sorted(p.name for p in paper_figures(r.folder))
    assert names == ["cables.png", "errors.png", "thrusts.png", "tracking.png", "trajectory3d.png"]
    assert all((r.folder / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)
    hover = run_scenario(SCENARIOS / "plant_hover.toml", tmp_path / "hover", ["stop_time=0.1"], "direct",
                         registered_fmus)
    assert "tracking.png" not in {p.name for p in paper_figures(hover.folder)}   # no reference recorded


def test_a_run_without_any_figures_signals_does_not_load_matplotlib(tmp_path, monkeypatch):
    """The toy loop records no signal of a paper figure: no figure, and matplotlib is not imported (an
    import of it fails here)."""
    r = run_scenario(SCENARIOS / "toy_loop.toml", tmp_path / "toy", ["stop_time=0.1"], "direct")
    assert r.status == "ok", r.error
    for name in ("matplotlib", "matplotlib.pyplot"):
        monkeypatch.setitem(sys.modules, name, None)
    assert paper_figures(r.folder) == []
    assert sorted(p.name for p in r.folder.iterdir()) == ["results.csv", "summary.json"]
