"""`quadload plot RESULTS`: one panel per signal group (plant.load.x[1..3] share one), as PNG."""
from __future__ import annotations

import re
from pathlib import Path

from . import patterns
from .atomic import figure_path, save_figure
from .results import read_results

INDEX = re.compile(r"\[[^\]]*\]$")


def plot_target(results: Path, out: Path | None = None) -> Path:
    """The file `plot` writes: `out`, or results.png beside the CSV (a PNG when `out` has no suffix)."""
    results = Path(results)
    return figure_path(Path(out) if out else (results if results.is_dir() else results.parent) / "results.png")


def groups(columns: list[str]) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {}
    for k, name in enumerate(columns):
        if k:  # column 0 is time
            out.setdefault(INDEX.sub("", name), []).append(k)
    return out


def plot(results: Path, out: Path | None = None, select=None, max_panels: int = 16, on_warning=None) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns, data = read_results(results, on_warning)
    chosen = {g: ks for g, ks in groups(columns).items()
              if not select or any(patterns.match(p, columns[k]) for p in select for k in ks)}
    if not chosen:
        raise ValueError("no column to plot" + (f" matches {', '.join(select)}" if select else ""))
    names = list(chosen)[:max_panels]
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.8 * len(names) + 0.8), squeeze=False)
    for ax, g in zip(axes[:, 0], names):
        for k in chosen[g]:
            ax.plot(data[:, 0], data[:, k], label=columns[k][len(g):] or g, lw=1)
        ax.set_ylabel(g, fontsize=8)
        ax.grid(True, alpha=0.3)
        if len(chosen[g]) > 1:
            ax.legend(fontsize=6, loc="upper right", ncol=min(len(chosen[g]), 9))
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    written = save_figure(fig, plot_target(results, out), dpi=110)
    plt.close(fig)
    return written
