"""Every figure a run gets (the results pages of `quadload plot` and the paper's figures) labels every axis
with a unit and every group of lines with a legend, read back from the matplotlib figures themselves;
a results plot of more signal groups than fit a page goes on over several pages and says how many."""
from __future__ import annotations

import re

import pytest

import orchestrator.app.figures
import orchestrator.app.plot
from orchestrator.app.plot import PER_PAGE, plot
from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS

# one worker runs all its tests, so its module fixture is made once
pytestmark = pytest.mark.xdist_group("test_plot_labels")

UNIT = re.compile(r"\S \[[^\]]+\]$")      # "<what> [<unit>]"


def has_unit(label: str) -> bool:
    return bool(UNIT.search(label)) and orchestrator.app.plot.UNKNOWN not in label


RECORD = ('record.variables=["ref.ref.x[*]", "ref.ref.v[*]", "ref.ref.R[*]", "plant.load.*", "plant.cable[*].tension", '
          '"plant.cable[*].l", "plant.quad[*].f", "ctrl.ctrl.e_x[*]", "ctrl.ctrl.e_R[*]", "dist.dist.*"]')
GROUPS = 25       # ref x, v, R; load x, v, R, Omega, a, dOmega; 4 tensions, 4 lengths, 4 thrusts; e_x, e_R; F, M


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """0.2 s of the circle scenario recording what every paper figure needs (25 signal groups), plotted: the
    pages and figures written, what on_notice heard, and each (file name, matplotlib figure) saved, kept for
    reading back (save_figure wrapped in plot.py and figures.py; the files are written as usual)."""
    r = run_scenario(SCENARIOS / "circle_disturbed.toml", tmp_path_factory.mktemp("plots"),
                     ["stop_time=0.2", "record.interval=0.01", RECORD], "direct")
    assert r.status == "ok", r.error
    figures, said = [], []
    with pytest.MonkeyPatch.context() as mp:
        for module in (orchestrator.app.plot, orchestrator.app.figures):
            def keep(fig, path, save=module.save_figure, **options):
                figures.append((path.name, fig))
                return save(fig, path, **options)
            mp.setattr(module, "save_figure", keep)
        pages = plot(r.folder, on_notice=said.append)
        written = orchestrator.app.figures.paper_figures(r.folder)
    return r.folder, pages, written, said, figures


def unlabelled(fig) -> list[str]:
    """What is missing: an axis without '<what> [<unit>]' (a shared x axis counts as labelled if one of its
    sharers is), or more than one line without a legend (one on another panel of the figure with the same
    lines counts: tracking.png's x, y, z panels share theirs)."""
    missing = []
    shown = {tuple(line.get_label() for line in ax.get_lines()) for ax in fig.axes if ax.get_legend() is not None}
    for k, ax in enumerate(fig.axes):
        sharers = ax.get_shared_x_axes().get_siblings(ax)
        if not any(has_unit(a.get_xlabel()) for a in sharers):
            missing.append(f"axes {k}: x label {ax.get_xlabel()!r}")
        if not has_unit(ax.get_ylabel()):
            missing.append(f"axes {k}: y label {ax.get_ylabel()!r}")
        if hasattr(ax, "get_zlabel") and not has_unit(ax.get_zlabel()):
            missing.append(f"axes {k}: z label {ax.get_zlabel()!r}")
        lines = tuple(line.get_label() for line in ax.get_lines())
        if len(lines) > 1 and ax.get_legend() is None and lines not in shown:
            missing.append(f"axes {k}: {len(ax.get_lines())} lines, no legend")
    return missing


def test_every_axis_of_every_figure_has_a_label_with_a_unit(drawn):
    _, pages, written, _, figures = drawn
    names = [name for name, _ in figures]
    assert names == [p.name for p in pages + written]
    assert {"tracking.png", "trajectory3d.png", "errors.png", "cables.png", "thrusts.png"} <= set(names)
    problems = {name: unlabelled(fig) for name, fig in figures}
    assert not any(problems.values()), {k: v for k, v in problems.items() if v}
    # a 3-vector's lines are x, y, z, not [1] [2] [3]
    load_x = next(ax for _, fig in figures for ax in fig.axes if ax.get_ylabel() == "plant.load.x [m]")
    assert [t.get_text() for t in load_x.get_legend().get_texts()] == ["x", "y", "z"]


def test_a_results_plot_of_more_groups_than_fit_writes_pages_and_says_how_many(drawn):
    folder, pages, _, said, figures = drawn
    assert len(orchestrator.app.plot.groups(orchestrator.app.plot.read_results(folder)[0])) == GROUPS
    assert [len(fig.axes) for name, fig in figures if name.startswith("results")] == [PER_PAGE, GROUPS - PER_PAGE]
    assert [p.name for p in pages] == ["results.png", "results_2.png"] and all(p.is_file() for p in pages)
    assert said == [f"{GROUPS} signal groups, {PER_PAGE} per page: 2 pages, {pages[0]} to results_2.png"]
    assert [p.name for p in plot(folder, select=["plant.load.x[*]"], on_notice=said.append)] == ["results.png"]
    assert len(said) == 1      # one page: nothing to say
