"""`quadload animate RESULTS`: the run in 3-D, one frame every `speed / fps` simulated seconds.

Shown: the load as its box, each cable coloured by its tension (dotted grey when slack, i.e. not
pulling), each quadrotor as a cross of its body axes with its thrust vector f R e3, the reference
path (dashed) and the load's trail, the time. A frame shows the recorded sample nearest its time
(no interpolation: attitudes stay rotations). The view, axes and colour scale are fixed over the
run, so frames compare; that also lets the axes, ticks and legend be drawn once and only the
moving parts be drawn on a copy of them for each frame (text is most of a full redraw's cost).
GIF through Pillow by default; MP4 through ffmpeg. Presentation only.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # before pyplot: files only, no display needed

from PIL import Image  # noqa: E402

from .scene import Scene, read_scene  # noqa: E402
from .video import writer_for  # noqa: E402

ANIMATION_NAME = "animation.gif"
LOAD_COLOUR, QUAD_COLOUR, THRUST_COLOUR, TRAIL_COLOUR = "#d9a441", "#1f3b73", "#d62728", "#ff7f0e"
SLACK_COLOUR = "#9a9a9a"
ARM = 0.25            # m, half a quadrotor's cross as drawn
THRUST_LENGTH = 0.5   # m, the drawn length of the run's median thrust
THRUST_CLIP = 4.0     # drawn no longer than this many THRUST_LENGTHs (take-off peaks are 50 x the median)
TENSION_TOP = 95      # percentile of the positive tensions at the top of the colour scale (brighter: clipped)
# faces of the box as corner numbers (Scene.box_corners: bit 0, 1, 2 = sign on x, y, z)
FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def frame_samples(t: np.ndarray, fps: int, speed: float) -> np.ndarray:
    """Index of the sample nearest each frame's time t0 + k speed / fps, up to the last sample."""
    count = int(math.floor((t[-1] - t[0]) * fps / speed + 1e-9)) + 1
    times = t[0] + np.arange(count) * (speed / fps)
    if len(t) == 1:
        return np.zeros(count, int)
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    left = right - 1
    return np.where(times - t[left] <= t[right] - times, left, right)


def _limits(scene: Scene) -> np.ndarray:
    """(3, 2) axis ranges holding everything drawn over the run, with a margin."""
    pts = [scene.load_x, scene.quad_x.reshape(-1, 3), scene.anchor.reshape(-1, 3)]
    if scene.ref is not None:
        pts.append(scene.ref)
    pts = np.concatenate(pts)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if not len(pts):
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo)) + 0.5 * float(np.max(scene.size))
    return np.column_stack([lo - pad, hi + pad])


def _tension_norm(tension: np.ndarray):
    from matplotlib import colors
    pulling = tension[np.isfinite(tension) & (tension > 0)]
    return colors.Normalize(0.0, float(np.percentile(pulling, TENSION_TOP)) if pulling.size else 1.0)


class Animator:
    """The figure of a Scene: image(k) is frame k; pixels(k) says where its bodies land in it."""

    def __init__(self, scene: Scene, fps: int = 20, speed: float = 1.0, dpi: int = 80, size=(7.0, 5.2)):
        import matplotlib.pyplot as plt

        self.scene, self.dpi = scene, dpi
        self.samples = frame_samples(scene.t, fps, speed)
        self.fig = plt.figure(figsize=size, dpi=dpi, facecolor="white")
        # drawing order by zorder (not by depth), so the bodies always show above the paths
        ax = self.ax = self.fig.add_axes((0.0, 0.0, 0.86, 1.0), projection="3d", computed_zorder=False)
        self._axes(ax)
        if scene.ref is not None:
            ax.plot(*scene.ref.T, "k--", lw=0.8, zorder=1, label="reference")
        self.norm, self.cmap = _tension_norm(scene.tension), matplotlib.colormaps["viridis"]
        thrust = np.abs(scene.thrust[np.isfinite(scene.thrust)])
        median = float(np.median(thrust)) if thrust.size else 0.0
        self.thrust_scale = THRUST_LENGTH / (median if median > 0 else 1.0)
        self.moving = self._moving_artists(ax)
        self._legend(ax)
        cbar = self.fig.colorbar(matplotlib.cm.ScalarMappable(self.norm, self.cmap),
                                 cax=self.fig.add_axes((0.87, 0.25, 0.025, 0.5)), extend="max")
        cbar.set_label("cable tension [N]", fontsize=8)
        cbar.ax.tick_params(labelsize=7)
        self.fig.text(0.98, 0.96, scene.title, fontsize=9, ha="right")
        self.clock = self.fig.text(0.02, 0.96, "", family="monospace", fontsize=10)
        self.moving.append(self.clock)
        self._background = None

    def _axes(self, ax) -> None:
        limits = _limits(self.scene)
        for axis, (lo, hi), label in zip((ax.xaxis, ax.yaxis, ax.zaxis), limits, "xyz"):
            axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
            axis._axinfo["grid"].update(color=(0.85, 0.85, 0.85, 1.0), linewidth=0.5)
            getattr(ax, f"set_{label}lim")(lo, hi)
            getattr(ax, f"set_{label}label")(f"{label} [m]", fontsize=8, labelpad=-4)
        ax.set_box_aspect(np.ptp(limits, axis=1), zoom=1.15)
        ax.tick_params(labelsize=7, pad=-2)
        ax.view_init(elev=25, azim=-60)

    def _moving_artists(self, ax) -> list:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
        n = self.scene.n
        self.trail, = ax.plot([], [], [], color=TRAIL_COLOUR, lw=1.2, zorder=2, label="load trail")
        self.box = Poly3DCollection([], facecolor=LOAD_COLOUR, edgecolor="#5a3d0c", linewidths=0.6, zorder=3)
        ax.add_collection3d(self.box)
        self.cables = [ax.plot([], [], [], lw=1.6, zorder=4)[0] for _ in range(n)]
        self.thrusts = [ax.plot([], [], [], color=THRUST_COLOUR, lw=1.4, zorder=5)[0] for _ in range(n)]
        self.arms = [ax.plot([], [], [], color=QUAD_COLOUR, lw=1.6, zorder=6)[0] for _ in range(2 * n)]
        self.quads, = ax.plot([], [], [], "o", color=QUAD_COLOUR, ms=6, zorder=7, label="quadrotors")
        return [self.trail, self.box, *self.cables, *self.thrusts, *self.arms, self.quads]

    def _legend(self, ax) -> None:
        from matplotlib.lines import Line2D
        extra = [Line2D([], [], color=THRUST_COLOUR, lw=1.4, label="thrust f R e3"),
                 Line2D([], [], color=SLACK_COLOUR, lw=1.4, ls=":", label="slack cable")]
        handles = [h for h in ax.get_lines() if not h.get_label().startswith("_")] + extra
        self.fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, 0.93), fontsize=7, frameon=False)

    @property
    def frames(self) -> int:
        return len(self.samples)

    @property
    def size(self) -> tuple[int, int]:
        w, h = self.fig.canvas.get_width_height()
        return int(w), int(h)

    def update(self, frame: int) -> None:
        s, k = self.scene, int(self.samples[frame])
        self.trail.set_data_3d(*s.load_x[:k + 1].T)
        corners = s.box_corners(k)
        self.box.set_verts([corners[list(face)] for face in FACES])
        for j, line in enumerate(self.cables):
            line.set_data_3d(*np.array([s.quad_x[k, j], s.anchor[k, j]]).T)
            slack = not s.tension[k, j] > 0
            line.set_color(SLACK_COLOUR if slack else self.cmap(self.norm(s.tension[k, j])))
            line.set_linestyle(":" if slack else "-")
        for j in range(s.n):
            x, R = s.quad_x[k, j], s.quad_R[k, j]
            length = min(self.thrust_scale * s.thrust[k, j], THRUST_CLIP * THRUST_LENGTH)
            tip = x + length * R[:, 2]
            self.thrusts[j].set_data_3d(*np.array([x, tip]).T)
            for a in range(2):
                self.arms[2 * j + a].set_data_3d(*np.array([x - ARM * R[:, a], x + ARM * R[:, a]]).T)
        self.quads.set_data_3d(*s.quad_x[k].T)
        self.clock.set_text(f"t = {s.t[k]:7.2f} s")

    def _draw_background(self) -> None:
        """Everything that does not move, once; also fixes the projection the moving parts use."""
        for a in self.moving:
            a.set_visible(False)
        self.fig.canvas.draw()
        self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)
        for a in self.moving:
            a.set_visible(True)

    def image(self, frame: int) -> Image.Image:
        """Frame `frame` as an RGB image of self.size pixels."""
        if self._background is None:
            self._draw_background()
        self.update(frame)
        canvas = self.fig.canvas
        canvas.restore_region(self._background)
        for a in self.moving:
            if hasattr(a, "do_3d_projection"):
                a.do_3d_projection()
            self.fig.draw_artist(a)
        return Image.frombuffer("RGBA", self.size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")

    def project(self, points: dict[str, np.ndarray]) -> dict[str, tuple[float, float]]:
        """Where 3-D points land in a frame's image: (column, row) from the top left."""
        from mpl_toolkits.mplot3d import proj3d
        if self._background is None:
            self._draw_background()
        out = {}
        for name, p in points.items():
            x2, y2, _ = proj3d.proj_transform(*p, self.ax.M)
            col, row = self.ax.transData.transform((x2, y2))
            out[name] = (float(col), float(self.size[1] - row))
        return out

    def pixels(self, frame: int) -> dict[str, tuple[float, float]]:
        """Where the load's centre ("load") and each quadrotor ("quad[j]") land in frame's image."""
        s, k = self.scene, int(self.samples[frame])
        return self.project({"load": s.load_x[k], **{f"quad[{j + 1}]": s.quad_x[k, j] for j in range(s.n)}})

    def close(self) -> None:
        import matplotlib.pyplot as plt
        plt.close(self.fig)


def check_options(fps, speed) -> None:
    if not (isinstance(fps, int) and 1 <= fps <= 100):
        raise ValueError(f"--fps: must be a whole number of frames per second from 1 to 100, got {fps!r}")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise ValueError(f"--speed: must be a finite number > 0 (simulated seconds per second shown), got {speed!r}")


def animate(results: Path, out: Path | None = None, fps: int = 20, speed: float = 1.0, claim=None,
            on_warning=None, dpi: int = 80) -> Path:
    """Write the animation of a results folder (default RESULTS/animation.gif); its path. claim(name),
    if given, hears of the file before it is written when that is in the results folder."""
    check_options(fps, speed)
    folder = Path(results) if Path(results).is_dir() else Path(results).parent
    target = Path(out) if out is not None else folder / ANIMATION_NAME
    write = writer_for(target, fps)   # a bad --out fails before anything is drawn
    scene = read_scene(results, on_warning)
    if claim is not None and target.parent.resolve() == folder.resolve():
        claim(target.name)
    anim = Animator(scene, fps, speed, dpi)
    try:
        write(anim.image(k) for k in range(anim.frames))
    finally:
        anim.close()
    return target
