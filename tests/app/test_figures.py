"""A run's folder gets the paper's figures (PNG), for the signals that were recorded."""
from __future__ import annotations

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
