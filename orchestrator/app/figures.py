"""The paper's figures from a results folder, by signal name (a figure is skipped when its signals
were not recorded): tracking (Fig. 3), 3-D path with top and side views (Figs. 4 and 6), tracking
errors (Fig. 5), cable tensions and stretch, thrusts. Presentation only: no physics here."""
from __future__ import annotations

from pathlib import Path


from ..atomic import save_figure
from ..results import read_results

LOAD, REF = "plant.load.x[{}]", "ref.ref.x[{}]"
AXES = ("x", "y", "z")


def _series(columns, data, name):
    return data[:, columns.index(name)] if name in columns else None


def _all(columns, data, template, n):
    out = [_series(columns, data, template.format(k)) for k in range(1, n + 1)]
    return None if any(s is None for s in out) else out


def _count(columns, template):
    n = 0
    while template.format(n + 1) in columns:
        n += 1
    return n


def _stacked(plt, t, top, bottom, ncol=1):
    """One panel of series over time, and a second below it if `bottom`: each (series, labels, y label)."""
    panels = [top, bottom] if bottom else [top]
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 5), squeeze=False)
    for ax, (series, labels, ylabel) in zip(axes[:, 0], panels):
        for s, label in zip(series, labels):
            ax.plot(t, s, lw=1, label=label)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7, ncol=ncol)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    return fig


ERRORS, TENSION, THRUST = "ctrl.ctrl.e_x[{}]", "plant.cable[{}].tension", "plant.quad[{}].f"


def _any_figure(columns) -> bool:
    """Whether the signals of at least one figure below were recorded: a run without them (a toy loop)
    does not load matplotlib, about 1 s of a short run."""
    def recorded(template):
        return template.format(1) in columns
    return (recorded(LOAD) and recorded(REF)) or any(recorded(t) for t in (ERRORS, TENSION, THRUST))


def paper_figures(results: Path, claim=None, on_warning=None) -> list[Path]:
    """The figures written (each whole, through a temporary name); claim(name), if given, hears of
    each before it is written."""
    folder = Path(results)
    columns, data = read_results(folder, on_warning)
    if not _any_figure(columns):
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = data[:, 0]
    written = []

    def save(fig, name):
        fig.tight_layout()
        if claim is not None:
            claim(name)
        save_figure(fig, folder / name, dpi=110)
        plt.close(fig)
        written.append(folder / name)

    x, xd = _all(columns, data, LOAD, 3), _all(columns, data, REF, 3)
    if x and xd:
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
        for k, ax in enumerate(axes):
            ax.plot(t, xd[k], "k--", lw=1, label="desired")
            ax.plot(t, x[k], lw=1.2, label="load")
            ax.set_ylabel(f"{AXES[k]} [m]")
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8)
        axes[-1].set_xlabel("time [s]")
        save(fig, "tracking.png")
        fig = plt.figure(figsize=(11, 4))
        ax3 = fig.add_subplot(1, 3, 1, projection="3d")
        ax3.plot(*xd, "k--", lw=1, label="desired")
        ax3.plot(*x, lw=1.2, label="load")
        ax3.set_xlabel("x [m]")
        ax3.set_ylabel("y [m]")
        ax3.set_zlabel("z [m]")
        ax3.legend(fontsize=8)
        for i, (a, b, title) in enumerate(((0, 1, "top view (x, y)"), (0, 2, "side view (x, z)")), 2):
            ax = fig.add_subplot(1, 3, i)
            ax.plot(xd[a], xd[b], "k--", lw=1, label="desired")
            ax.plot(x[a], x[b], lw=1.2, label="load")
            ax.set_title(title, fontsize=9)
            ax.set_xlabel(f"{AXES[a]} [m]")
            ax.set_ylabel(f"{AXES[b]} [m]")
            ax.legend(fontsize=8)
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(alpha=0.3)
        save(fig, "trajectory3d.png")
    ex, eR = _all(columns, data, ERRORS, 3), _all(columns, data, "ctrl.ctrl.e_R[{}]", 3)
    if ex:
        save(_stacked(plt, t, (ex, [f"e_x {a}" for a in AXES], "position error [m]"),
                      eR and (eR, [f"e_R {k}" for k in (1, 2, 3)], "attitude error [1]")), "errors.png")
    n = _count(columns, TENSION)
    if n:
        T = _all(columns, data, TENSION, n)
        lengths = _all(columns, data, "plant.cable[{}].l", n)
        cables = [f"cable {j + 1}" for j in range(n)]
        save(_stacked(plt, t, (T, cables, "tension [N]"), lengths and (lengths, cables, "length [m]"), ncol=n),
             "cables.png")
    n = _count(columns, THRUST)
    if n:
        fig, ax = plt.subplots(figsize=(7, 3))
        for j, f in enumerate(_all(columns, data, THRUST, n)):
            ax.plot(t, f, lw=1, label=f"quadrotor {j + 1}")
        ax.set_ylabel("thrust [N]")
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7, ncol=n)
        ax.grid(alpha=0.3)
        save(fig, "thrusts.png")
    return written
