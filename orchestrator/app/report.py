"""`quadload report RESULTS`: RESULTS/report.html, one self-contained page about one run.

The page holds the scenario and its settings, the scores (beside the paper's when the scenario
names them), the paper's figures, the animation, the warnings, and what produced the run (git
commit, each model's FMU and GUID, versions). Images are inline (data: URIs), the style is in the
page, there is no script and no link out: it opens the same from a mail attachment as from disk.
No wall time or date goes in, so the same run gives the same page.
"""
from __future__ import annotations

import base64
import html
from pathlib import Path

from .. import atomic
from ..results import CSV_NAME, SUMMARY_NAME, load_summary
from ..results import package_version

REPORT_NAME = "report.html"
FIGURES = (("tracking.png", "Load position against the reference (the paper's Fig. 3)"),
           ("trajectory3d.png", "The path in 3-D, from above and from the side (Figs. 4 and 6)"),
           ("errors.png", "Tracking errors (Fig. 5)"),
           ("cables.png", "Cable tensions and lengths"),
           ("thrusts.png", "Quadrotor thrusts"))
STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 980px; color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.5em 0; } td, th { border: 1px solid #ccc; padding: 2px 8px; }
th { background: #f2f2f2; text-align: left; } td.num { text-align: right; font-family: monospace; }
code, pre { font-family: monospace; font-size: 0.9em; } pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; } .failed { color: #b00; font-weight: bold; } .ok { color: #070; }
"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _data_uri(path: Path, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _table(head: list[str], rows: list[list], numeric: set[int] = frozenset()) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr>"]
    for row in rows:
        cells = (f'<td class="num">{_e(c)}</td>' if k in numeric else f"<td>{_e(c)}</td>" for k, c in enumerate(row))
        out.append("<tr>" + "".join(cells) + "</tr>")
    return "\n".join(out + ["</table>"])


def _number(x) -> str:
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def _command(s: dict) -> str:
    import shlex
    words = ["quadload", "run", s.get("scenario", "SCENARIO"), "--backend", s.get("backend", "fmu")]
    for a in s.get("set") or []:
        words += ["--set", a]
    return " ".join(shlex.quote(str(w)) for w in words)


def _settings(s: dict) -> str:
    times = s.get("times", {})
    rows = [["scenario", s.get("scenario", "")], ["description", s.get("description", "")],
            ["backend", s.get("backend", "")], ["coupling", s.get("coupling", "")],
            ["extrapolation", s.get("extrapolation", "")]]
    rows += [[f"{k.replace('_', ' ')} [s]", v] for k, v in times.items()]
    rows.append(["--set", " ".join(s.get("set") or []) or "(none)"])
    rows.append(["run again with", _command(s)])
    out = [_table(["setting", "value"], rows)]
    steps = s.get("metrics", {}).get("instances", {})
    inst_rows = []
    for name, values in s.get("start_values", {}).items():
        info = steps.get(name, {})
        shown = ", ".join(f"{k} = {_number(v)}" for k, v in values.items()) or "(model defaults)"
        inst_rows.append([name, info.get("model", ""), info.get("step", ""), shown])
    if inst_rows:
        out.append("<p>Instances, their communication step and the start values the scenario sets:</p>")
        out.append(_table(["instance", "model", "step [s]", "start values set"], inst_rows))
    if s.get("connections"):
        out.append(f"<details><summary>{len(s['connections'])} connections, order "
                   f"{_e(' -> '.join(s.get('order', [])))}</summary><pre>{_e(chr(10).join(s['connections']))}</pre></details>")
    return "\n".join(out)


def _paper_gains(scores: dict) -> str:
    """For a run scored against the paper's nominal table: what the paper's own gains give as the
    continuous-time loop they are for (components.control.paper_gains: stored figures, not rerun here)."""
    from components.control import paper_gains as pg
    reference = tuple(r.get("reference_mse") for r in scores["signals"])
    if reference != pg.PAPER_MSE:
        return ""
    rows = [[r["label"], _number(r["mse"]), _number(c), _number(paper)]
            for r, c, paper in zip(scores["signals"], pg.CONTINUOUS_MSE, pg.PAPER_MSE)]
    gains = ", ".join(f"{k} = {v:g}" for k, v in pg.PAPER_GAINS.items())
    return (f"<p>The paper's own gains ({_e(gains)}) as the continuous-time loop they are for (reduced model, "
            "ideal thrust, the law in every RK4 stage at 2 ms, 40 s): stored figures, reproduced by "
            f"<code>{_e(pg.COMMAND)}</code>; every sampled co-simulation of those gains diverges (docs/control.md).</p>"
            + _table(["axis", "MSE, this run", "MSE, paper's gains, continuous-time loop", "MSE, paper"], rows,
                     numeric={1, 2, 3}))


def _scores(s: dict) -> str:
    scores = s.get("scores") or {}
    if not scores.get("signals"):
        return "<p>The scenario scores no signal.</p>"
    rows, has_ref = [], any("reference_mse" in r for r in scores["signals"])
    for r in scores["signals"]:
        row = [r["label"], r["signal"], _number(r["mse"])]
        if has_ref:
            row += [_number(r.get("reference_mse", "")), f"{r['ratio']:.2f}" if "ratio" in r else ""]
        row += [_number(r["max_abs"]), _number(r["final"])]
        rows.append(row)
    head = ["axis", "signal", "MSE"] + (["reference MSE", "ratio"] if has_ref else []) + ["max |e|", "final"]
    note = f"<p>Reference: {_e(scores['reference'])}; {scores['samples']} samples.</p>" if scores.get("reference") else ""
    return _table(head, rows, numeric=set(range(2, len(head)))) + note + _paper_gains(scores)


def _figures(folder: Path, written: list[Path]) -> str:
    out = []
    for name, caption in FIGURES:
        path = folder / name
        if path in written:
            out.append(f'<figure id="{_e(path.stem)}"><img src="{_data_uri(path, "image/png")}" alt="{_e(caption)}">'
                       f"<figcaption>{_e(caption)}</figcaption></figure>")
    return "\n".join(out) or "<p>No figure: the signals they plot were not recorded.</p>"


def _animation(path: Path | None, problem: str | None) -> str:
    if path is None:
        return f"<p>No animation: {_e(problem)}</p>"
    return (f'<figure id="animation"><img src="{_data_uri(path, "image/gif")}" alt="animation of the run">'
            "<figcaption>The load (box), the cables coloured by tension (dotted: slack), the quadrotors with "
            "their thrust vectors (red), the reference (dashed) and the load's trail.</figcaption></figure>")


def _warnings(s: dict) -> str:
    """The warnings as the run summarised them (an episode kind, such as a cable in compression, in one
    line), then every episode."""
    warnings, episodes = s.get("warnings") or [], s.get("episodes") or []
    if not warnings and not episodes:
        return "<p>No warning.</p>"
    out = ["<ul>" + "".join(f"<li>{_e(w)}</li>" for w in warnings) + "</ul>"]
    if episodes:
        rows = [[e.get("instance", ""), e.get("subject", ""), e.get("condition", ""), _number(e.get("start")),
                 "(end of run)" if e.get("end") is None else _number(e.get("end")),
                 f"{_number(e.get('worst'))} {e.get('unit', '')}".strip()] for e in episodes]
        out.append(f"<details><summary>every episode ({len(episodes)})</summary>"
                   + _table(["instance", "what", "condition", "from [s]", "to [s]", "worst"], rows, {3, 4, 5})
                   + "</details>")
    return "\n".join(out)


def _provenance(s: dict) -> str:
    v = dict(s.get("versions", {}))
    git = v.pop("git", {}) or {}
    commit = git.get("commit") or "unknown (not a git checkout)"
    rows = [["git commit", commit + (" (with uncommitted changes)" if git.get("dirty") else "")]]
    rows += [[k, x] for k, x in v.items() if x is not None]
    rows.append(["figures and animation drawn with", f"matplotlib {package_version('matplotlib')}, Pillow {package_version('pillow')}"])
    out = [_table(["what", "version"], rows)]
    models = s.get("models") or {}
    if models:
        mrows = [[name, m.get("guid", ""), Path(m["fmu"]).name if m.get("fmu") else "",
                  m.get("generation_tool", "") + ("; Python block" if m.get("python_block") else "")]
                 for name, m in models.items()]
        out.append(_table(["model", "GUID", "FMU", "generated by"], mrows))
    return "\n".join(out)


def _status(s: dict) -> str:
    if s.get("status") == "ok":
        m = s.get("metrics", {})
        return f'<p class="ok">Completed: {m.get("samples")} samples to t = {m.get("final_time")} s.</p>'
    why = s.get("error_headline") or s.get("error")
    return f'<p class="failed">Run {_e(s.get("status"))}' + (f": {_e(why)}" if why else "") + "</p>"


def _fresh_animation(folder: Path, claim, on_warning) -> tuple[Path | None, str | None]:
    """The folder's animation (with its defaults), drawn now unless one newer than its results is there
    (an animation drawn with other options is kept); else (None, why not)."""
    from .animate import ANIMATION_NAME, animate
    from .scene import MissingSignals
    path, csv = folder / ANIMATION_NAME, folder / CSV_NAME
    if path.is_file() and path.stat().st_mtime_ns >= csv.stat().st_mtime_ns:
        return path, None
    try:
        return animate(folder, path, claim=claim, on_warning=on_warning), None
    except MissingSignals as e:
        return None, str(e)


def write_report(results: Path, on_notice=None, on_warning=None) -> Path:
    """RESULTS/report.html from the folder's summary.json and results.csv (figures and animation made as
    needed), holding the folder while it writes; each file is listed as the run's own before it is written."""
    from .figures import paper_figures
    from ..lock import folder_lock
    from ..run_folder import claim
    folder = Path(results)
    with folder_lock(folder, "report", on_notice, create=False):
        s = load_summary(folder, on_warning)
        if s is None:
            raise FileNotFoundError(f"no run summary: {folder / SUMMARY_NAME} (is {folder} a results folder of "
                                    "quadload run?)")

        def own(name):
            claim(folder, name)

        if (folder / CSV_NAME).is_file():
            written = paper_figures(folder, own, on_warning)
            animation, problem = _fresh_animation(folder, own, on_warning)
        else:
            written, animation, problem = [], None, f"{folder / CSV_NAME} does not exist"
        own(REPORT_NAME)
        return atomic.write_text(folder / REPORT_NAME, _page(s, folder, written, animation, problem))


def _page(s: dict, folder: Path, written: list[Path], animation: Path | None, problem: str | None) -> str:
    title = f"quadload run: {Path(s.get('scenario', folder.name)).stem}"
    sections = [("Scenario and settings", _settings(s)), ("Scores", _scores(s)),
                ("Figures", _figures(folder, written)), ("Animation", _animation(animation, problem)),
                ("Warnings", _warnings(s)), ("Provenance", _provenance(s))]
    body = "\n".join(f'<h2 id="{_e(h.lower().split()[0])}">{_e(h)}</h2>\n{text}' for h, text in sections)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n<title>{_e(title)}</title>\n'
            f"<style>{STYLE}</style>\n</head>\n<body>\n<h1>{_e(title)}</h1>\n{_status(s)}\n{body}\n</body>\n</html>\n")
