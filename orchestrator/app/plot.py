"""`quadload plot RESULTS`: one panel per signal group (plant.load.x[1..3] share one), as PNG pages.

Each panel's y axis names the group and its unit (summary.json's `units`, recorded by the run from
the models), a 3-vector's lines are x, y, z. At most `per_page` panels fit a page: more groups go
on further pages (results.png, results_2.png, ...), and on_notice says how many were written.
"""
from __future__ import annotations

import re
from pathlib import Path

from .. import patterns
from ..atomic import figure_path, save_figure
from ..results import csv_column, load_summary, read_results

INDEX = re.compile(r"\[[^\]]*\]$")
PER_PAGE = 16
XYZ = {"[1]": "x", "[2]": "y", "[3]": "z"}
UNKNOWN = "unit not recorded"


def plot_target(results: Path, out: Path | None = None) -> Path:
    """The file `plot` writes (its first page): `out`, or results.png beside the CSV (a PNG when `out` has
    no suffix)."""
    results = Path(results)
    return figure_path(Path(out) if out else (results if results.is_dir() else results.parent) / "results.png")


def page_path(first: Path, page: int) -> Path:
    """Page 1 is `first`; page k is <stem>_k<suffix> beside it."""
    return first if page == 1 else first.with_name(f"{first.stem}_{page}{first.suffix}")


def groups(columns: list[str]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, name in enumerate(columns):
        if k:  # column 0 is time
            out.setdefault(INDEX.sub("", name), []).append(k)
    return out


def recorded_units(results: Path) -> dict[str, str]:
    """CSV column -> unit, as the run recorded them in summary.json ({} without one)."""
    results = Path(results)
    summary = load_summary(results if results.is_dir() else results.parent)
    units = summary.get("units") if isinstance(summary, dict) else None
    return {csv_column(k): u for k, u in units.items()} if isinstance(units, dict) else {}


def _labels(columns: list[str], group: str, ks: list[int]) -> list[str]:
    """The lines' legend labels: x, y, z for a 3-vector, else each column's index (or the group's name)."""
    suffixes = [columns[k][len(group):] for k in ks]
    if sorted(suffixes) == sorted(XYZ):
        return [XYZ[s] for s in suffixes]
    return [s or group for s in suffixes]


def plot(results: Path, out: Path | None = None, select=None, per_page: int = PER_PAGE, on_warning=None,
         on_notice=None, claim=None) -> list[Path]:
    """The pages written; claim(name), if given, hears of each page's file name before it is written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns, data = read_results(results, on_warning)
    units = recorded_units(results)
    chosen = {g: ks for g, ks in groups(columns).items()
              if not select or any(patterns.match(p, columns[k]) for p in select for k in ks)}
    if not chosen:
        raise ValueError("no column to plot" + (f" matches {', '.join(select)}" if select else ""))
    names = list(chosen)
    pages = [names[i:i + per_page] for i in range(0, len(names), per_page)]
    first, written = plot_target(results, out), []
    for number, page in enumerate(pages, 1):
        fig, axes = plt.subplots(len(page), 1, sharex=True, figsize=(8, 1.8 * len(page) + 1.0), squeeze=False)
        for ax, g in zip(axes[:, 0], page):
            for k, label in zip(chosen[g], _labels(columns, g, chosen[g])):
                ax.plot(data[:, 0], data[:, k], label=label, lw=1)
            ax.set_ylabel(f"{g} [{units.get(columns[chosen[g][0]]) or UNKNOWN}]", fontsize=8)
            ax.grid(True, alpha=0.3)
            if len(chosen[g]) > 1:
                ax.legend(fontsize=6, loc="upper right", ncol=min(len(chosen[g]), 9))
        axes[-1, 0].set_xlabel("time [s]")
        if len(pages) > 1:
            start = names.index(page[0]) + 1
            fig.suptitle(f"signal groups {start} to {start + len(page) - 1} of {len(names)} (page {number} of "
                         f"{len(pages)})", fontsize=9)
        fig.tight_layout()
        target = page_path(first, number)
        if claim is not None:
            claim(target.name)
        written.append(save_figure(fig, target, dpi=110))
        plt.close(fig)
    if len(pages) > 1 and on_notice is not None:
        on_notice(f"{len(names)} signal groups, {per_page} per page: {len(pages)} pages, {written[0]} to "
                  f"{written[-1].name}")
    return written
