"""`quadload study`: run sweeps, analyse them (analysis.py) and write report.md with a PNG and a CSV
table per sweep. Only what the inputs determine goes into the files (no wall times, no dates), so the
same sweeps give the same bytes."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .. import atomic
from ..lock import folder_lock
from ..run_folder import claim_files, out_folder
from .analysis import Section, analyse, check_study, fmt
from .sweep import load_sweep
from .sweep_run import check_cases, run_sweep, shared_executor

REPORT = "report.md"


def _figure(section: Section, target: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p, kind = section.plot, section.kind
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    if kind == "deviation":
        for g, s in p["series"].items():
            for what, style in (("max", "o-"), ("rms", "s--")):
                if s["x"]:
                    ax.loglog(s["x"], s[what], style, label=f"{g} {what.upper() if what == 'rms' else what} "
                              f"(slope {s['slope_' + what]:.2f})")
        ax.set_xlabel(p["axis"])
        ax.set_ylabel(f"deviation from '{p['reference']}'")
    elif kind == "threshold":
        x = [a for a, _, _ in p["points"]]
        y = [b if math.isfinite(b) else np.nan for _, b, _ in p["points"]]
        ax.semilogy(x, y, "o-", label="max |error| after transient")
        lost = [a for a, b, _ in p["points"] if not math.isfinite(b)]
        if lost:
            top = max([b for b in y if np.isfinite(b)] + [p["tolerance"]])
            ax.plot(lost, [top] * len(lost), "rx", ms=10, label="did not complete")
        ax.axhline(p["tolerance"], color="k", ls=":", label=f"tolerance {fmt(p['tolerance'])}")
        good, bad = p["boundary"]
        if good is not None and bad is not None:
            ax.axvspan(good, bad, color="orange", alpha=0.2, label="boundary")
        ax.set_xlabel(p["axis"])
        ax.set_ylabel("error [m]")
    elif kind == "heatmap":
        with np.errstate(divide="ignore", invalid="ignore"):
            image = np.log10(p["mse"])
        im = ax.imshow(image, origin="lower", cmap="viridis", aspect="auto")
        fig.colorbar(im, ax=ax, label="log10 tracking MSE [m^2]")
        for i in range(len(p["y"])):
            for k in range(len(p["x"])):
                if not p["stable"][i, k]:
                    ax.text(k, i, "unstable", ha="center", va="center", color="red", fontsize=8, weight="bold")
        ax.set_xticks(range(len(p["x"])), [fmt(v) for v in p["x"]])
        ax.set_yticks(range(len(p["y"])), [fmt(v) for v in p["y"]])
        ax.set_xlabel(p["xaxis"])
        ax.set_ylabel(p["yaxis"])
    elif kind == "convergence":
        for name, s in p["series"].items():
            x = [a for a, b in zip(s["x"], s["y"]) if b <= p["tolerance"]]
            y = [b for b in s["y"] if b <= p["tolerance"]]
            if x:
                ax.loglog(x, y, "o-", label=f"{name} (order {s['order']:.2f})")
        ax.set_xlabel(p["axis"])
        ax.set_ylabel(f"max {p['signal']} error against '{p['reference']}'")
    elif kind == "trend":
        if p["x"]:
            ax.loglog(p["x"], p["y"], "o-", label=f"ultimate bound (slope {p['slope']:.2f})")
        ax.set_xlabel(p["axis"])
        ax.set_ylabel("max |error| after transient [m]")
    elif kind == "scaling":
        if p["x"]:
            ax.semilogy(p["x"], p["mse"], "o-", label="tracking MSE")
            peaks = ax.twinx()   # the peaks in their own unit, on the right
            for (name, y), style in zip(p["peaks"].items(), ("s--", "^:", "v-.", "d--")):
                peaks.plot(p["x"], y, style, color="tab:red", label=f"peak {name}")
            peaks.set_ylabel("peak")
            peaks.legend(fontsize=8, loc="center right")
        ax.set_xlabel(p["axis"])
        ax.set_ylabel("tracking MSE [m^2]")
    if kind != "heatmap":
        ax.grid(alpha=0.3, which="both")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "no case completed", transform=ax.transAxes, ha="center", color="red")
    ax.set_title(section.title, fontsize=10)
    fig.tight_layout()
    atomic.save_figure(fig, target, dpi=100, metadata={"Software": None})
    plt.close(fig)


def _table(section: Section, target: Path) -> None:
    with atomic.replacing(target) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(section.columns)
        for row in section.rows:
            w.writerow([repr(x) if isinstance(x, float) else x for x in row])


def _markdown(section: Section, png: str, table: str) -> str:
    s = section.sweep
    lines = [f"## {section.title}", "", f"Sweep `{s.path.name}` on `{s.base.name}` ({len(s.cases)} cases, backend "
             f"{s.backend}{', quick grid' if s.quick else ''}).", ""]
    if section.text:
        lines += [section.text.strip(), ""]
    lines += ["**Measured:**", ""] + [f"- {f}" for f in section.findings] + ["", f"![{section.title}]({png})", ""]
    lines.append("| " + " | ".join(section.columns) + " |")
    lines.append("|" + " --- |" * len(section.columns))
    for row in section.rows:
        lines.append("| " + " | ".join(fmt(x).replace("|", "/") for x in row) + " |")
    lines += ["", f"Table: [{table}]({table}).", ""]
    return "\n".join(lines)


def study(sweep_files, out: Path, quick: bool = False, workers: int | None = None, scheduler: str | None = None,
          fmu_dir: Path | None = None, backend: str | None = None, on_progress=None, command: str = "",
          on_notice=None, force: bool = False) -> Path:
    """Run every sweep (finished cases are reused), analyse each, write out/report.md; its path.
    The study holds out/ (and each sweep its own folder) for its whole run (orchestrator/lock.py).
    NotOurs, before anything runs, if out/ holds a report.md or a sweep's PNG or CSV that quadload
    did not write (unless `force`)."""
    out = Path(out)
    sweeps = [load_sweep(f, quick, backend) for f in sweep_files]
    for sw in sweeps:  # every file checked before anything runs
        check_study(sw)
        check_cases(sw, fmu_dir)
    with folder_lock(out_folder(out), "study", on_notice):
        names = [REPORT, *(f"{sw.name}{ext}" for sw in sweeps for ext in (".png", ".csv"))]
        claim_files(out, names, force, on_notice)
        return _write_study(sweeps, out, workers, scheduler, fmu_dir, on_progress, command, on_notice)


DEFAULT_TITLE = "Timescale-separation study"


def _write_study(sweeps, out: Path, workers, scheduler, fmu_dir, on_progress, command, on_notice) -> Path:
    titles = list(dict.fromkeys(sw.title for sw in sweeps if sw.title))
    head = [f"# {'; '.join(titles) or DEFAULT_TITLE}", ""]
    if command:
        head += ["Reproduce with (the FMUs built first: `python -m fmus.build --out build/fmus`; see docs/study.md):",
                 "", "```", command, "```", ""]
    summary, parts = ["## Summary", ""], []
    with shared_executor(workers, scheduler) as pool:
        for sw in sweeps:
            results = run_sweep(sw, out / sw.name, workers, scheduler, fmu_dir,
                                (lambda *a, n=sw.name: on_progress(n, *a)) if on_progress else None, check=False,
                                on_notice=on_notice, pool=pool)
            section = analyse(sw, results)
            _figure(section, out / f"{sw.name}.png")
            _table(section, out / f"{sw.name}.csv")
            summary += [f"- {section.title}: " + " ".join(section.findings)]
            parts.append(_markdown(section, f"{sw.name}.png", f"{sw.name}.csv"))
            # what is done so far survives an interruption
            atomic.write_text(out / REPORT, "\n".join(head + summary + [""] + parts))
    return out / REPORT
