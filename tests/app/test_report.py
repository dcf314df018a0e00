"""`quadload report`: one self-contained HTML page about a run."""
from __future__ import annotations

import base64
import json
import re

import pytest

from components.control import paper_gains
from orchestrator.app.report import FIGURES

from support.scenarios import SCENARIOS
from support.report import cli

# the paper run, its animation and its report are made once per worker: these modules share a worker
pytestmark = pytest.mark.xdist_group("paper_run")

FIGURE = re.compile(r'<figure id="([^"]+)"><img src="data:(image/(?:png|gif));base64,([A-Za-z0-9+/=]+)"')
PAPER_MSE = (0.036, 0.051, 0.086)


def figure_images(page: str) -> dict[str, tuple[str, bytes]]:
    """{figure id: (MIME type, decoded bytes)} of the page's inline images."""
    return {m[1]: (m[2], base64.b64decode(m[3])) for m in FIGURE.finditer(page)}


def test_report_is_one_page_with_the_figures_and_animation_inline(paper_run, paper_report):
    report, printed = paper_report
    assert printed.strip() == str(report) and report == paper_run / "report.html"
    page = report.read_text(encoding="utf-8")
    images = figure_images(page)
    for name in ("tracking", "trajectory3d", "errors", "cables", "thrusts"):
        mime, data = images[name]
        assert mime == "image/png" and data == (paper_run / f"{name}.png").read_bytes()
    mime, data = images["animation"]
    assert mime == "image/gif" and data == (paper_run / "animation.gif").read_bytes()
    assert len(images) == len(FIGURES) + 1
    # nothing to fetch: every src and href is inline data, no URL of any scheme, no script or stylesheet link
    attributes = re.findall(r'\b(?:src|href|srcset|poster|data)\s*=\s*["\']?([^"\'\s>]*)', page)
    assert len(attributes) == len(images) and all(a.startswith("data:") for a in attributes)
    assert not re.search(r"[a-z][a-z0-9+.-]*://", page, re.I)
    assert not re.search(r"<script|<link|<iframe|<object|<embed|@import|url\(", page, re.I)
    print(f"\n{report.name}: {report.stat().st_size} bytes, {len(images)} inline images")


def test_report_scores_beside_the_papers_and_provenance_without_wall_times(paper_run, paper_report):
    page = paper_report[0].read_text(encoding="utf-8")
    summary = json.loads((paper_run / "summary.json").read_text())
    rows = re.findall(r"<tr><td>([xyz])</td><td>(ctrl\.ctrl\.e_x\[\d\])</td>((?:<td[^>]*>[^<]*</td>)+)</tr>", page)
    assert [r[0] for r in rows] == ["x", "y", "z"]
    for (label, signal, cells), score, paper in zip(rows, summary["scores"]["signals"], PAPER_MSE):
        values = re.findall(r"<td[^>]*>([^<]*)</td>", cells)
        assert signal == score["signal"]
        assert float(values[0]) == float(f"{score['mse']:.4g}")       # the run's MSE
        assert float(values[1]) == paper                               # the paper's, beside it
        assert float(values[2]) == round(score["mse"] / paper, 2)
    assert "paper, Section VII (nominal)" in page
    # beside them, the paper's own gains as the continuous-time loop (stored figures, with their command)
    gains = re.findall(r'<tr><td>([xyz])</td><td class="num">([^<]*)</td><td class="num">([^<]*)</td>'
                       r'<td class="num">([^<]*)</td></tr>', page)
    assert [g[0] for g in gains] == ["x", "y", "z"]
    for (label, this_run, continuous, paper), score, c, p in zip(gains, summary["scores"]["signals"],
                                                                 paper_gains.CONTINUOUS_MSE, PAPER_MSE):
        assert (float(this_run), float(continuous), float(paper)) == (float(f"{score['mse']:.4g}"), c, p)
    assert "<code>python -m components.control.paper_gains</code>" in page
    assert summary["versions"]["git"]["commit"] in page
    for model, info in summary["models"].items():
        assert info["guid"] in page and model in page
    for key in ("numpy", "fmpy", "python"):
        assert summary["versions"][key] in page
    text = FIGURE.sub("", page)   # base64 may spell anything
    assert "wall" not in text.lower()
    assert "init.load.x[1] = 1.5" in page and "stop_time=5.0" in page     # the settings


def test_the_same_run_gives_the_same_page(tmp_path):
    from orchestrator.run import run_scenario
    pages = []
    for name in ("a", "b"):
        r = run_scenario(SCENARIOS / "paper_nominal.toml", tmp_path / name, ["stop_time=0.5"], "direct")
        assert r.status == "ok", r.error
        rc, out, err = cli("report", r.folder)
        assert rc == 0, err
        pages.append((r.folder / "report.html").read_bytes())
    assert pages[0] == pages[1]


def test_run_with_report_writes_it_at_the_end(tmp_path):
    folder = tmp_path / "run"
    rc, out, err = cli("run", SCENARIOS / "paper_nominal.toml", "--backend", "direct", "--set", "stop_time=0.3",
                       "--out", folder, "--report")
    assert rc == 0, err
    assert out.strip().splitlines()[-1] == str(folder / "report.html")
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert set(figure_images(page)) == {"tracking", "trajectory3d", "errors", "cables", "thrusts", "animation"}
    # the report and its animation are the run's own files: a rerun into the folder removes them (a toy
    # run: the run before's files go whatever the new run writes)
    files = json.loads((folder / "summary.json").read_text())["files"]
    assert {"animation.gif", "report.html"} <= set(files)
    figures = {f"{name}.png" for name in ("tracking", "trajectory3d", "errors", "cables", "thrusts")}
    assert figures <= set(files) and all((folder / f).is_file() for f in figures)   # drawn once, by the report
    rc, _, err = cli("run", SCENARIOS / "toy_loop.toml", "--backend", "direct", "--set", "stop_time=0.1",
                     "--out", folder)
    assert rc == 0, err
    assert not (folder / "report.html").exists() and not (folder / "animation.gif").exists()


def test_a_run_without_the_signals_still_gets_a_report_that_says_why(tmp_path):
    folder = tmp_path / "toy"
    rc, _, err = cli("run", SCENARIOS / "toy_loop.toml", "--backend", "direct", "--set", "stop_time=0.1",
                     "--out", folder, "--report")
    assert rc == 0, err
    page = (folder / "report.html").read_text(encoding="utf-8")
    assert "No animation: " in page and "cannot animate, signals not recorded: plant.load.x[*]" in page
    assert "No figure: the signals they plot were not recorded." in page
    assert not figure_images(page)


def test_report_needs_a_run_summary(tmp_path):
    rc, out, err = cli("report", tmp_path)
    assert rc == 1 and out == ""
    assert err.strip() == (f"quadload: error: no run summary: {tmp_path / 'summary.json'} "
                           f"(is {tmp_path} a results folder of quadload run?)")


def test_warnings_show_as_the_run_summarised_them_with_every_episode():
    from orchestrator.app.report import _warnings
    text = _warnings({"warnings": ["instance 'plant': Plant: cable 3 in compression 2 times from t = 0.028 s to "
                                   "0.2 s, worst tension -1.7 N"],
                      "episodes": [{"instance": "plant", "subject": "cable 3", "condition": "compression",
                                    "start": 0.028, "end": 0.05, "worst": -1.7, "unit": "N"},
                                   {"instance": "plant", "subject": "cable 3", "condition": "compression",
                                    "start": 0.19, "end": None, "worst": -0.2, "unit": "N"}]})
    assert "<li>instance &#x27;plant&#x27;: Plant: cable 3 in compression 2 times" in text
    assert "every episode (2)" in text and "(end of run)" in text and "-1.7 N" in text
    assert _warnings({"warnings": []}) == "<p>No warning.</p>"


def test_the_paper_gains_table_is_for_the_papers_nominal_case_only():
    from orchestrator.app.report import _paper_gains
    rows = [{"label": a, "mse": 0.1, "reference_mse": r} for a, r in zip("xyz", (0.0398, 0.0804, 0.1048))]
    assert _paper_gains({"signals": rows}) == ""          # the disturbed case: the stored figures are nominal
    for row, r in zip(rows, PAPER_MSE):
        row["reference_mse"] = r
    assert "continuous-time loop" in _paper_gains({"signals": rows})
