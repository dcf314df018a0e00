"""What an animation shows, read from a results folder: the load's pose and box, each quadrotor's
position, attitude and thrust, each cable's ends and tension, the reference path.

The plant instance is the one whose `load.x[1]` was recorded (`plant` in the shipped scenarios);
the number of quadrotors is however many were recorded. A cable is drawn from its quadrotor to
the point `quad.x + l q` (its own recorded direction and length), so no attachment parameter is
needed. The box's edges are the plant's `load.size[1..3]`: as the run set them (summary.json's
start values), else the Plant's default.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from components.errors import QuadloadError
from components.plant.params import BOX_SIZE

from .figures import REF
from ..results import CSV_NAME, load_summary, read_results


class MissingSignals(QuadloadError, ValueError):
    """A results folder that lacks what is needed, named by signal."""


@dataclass(frozen=True)
class Scene:
    t: np.ndarray            # (T,) s
    load_x: np.ndarray       # (T, 3)
    load_R: np.ndarray       # (T, 3, 3) body to inertial
    size: np.ndarray         # (3,) box edges along body x, y, z
    quad_x: np.ndarray       # (T, n, 3)
    quad_R: np.ndarray       # (T, n, 3, 3)
    thrust: np.ndarray       # (T, n) N, along quad_R e3
    anchor: np.ndarray       # (T, n, 3) the load end of each cable
    tension: np.ndarray      # (T, n) N, <= 0: slack (or compressed)
    ref: np.ndarray | None   # (T, 3) the desired load position, if recorded
    title: str = ""

    @property
    def n(self) -> int:
        return self.quad_x.shape[1]

    def box_corners(self, k: int) -> np.ndarray:
        """(8, 3) corners of the load's box at sample k: corner c has signs (bit 0, 1, 2) on x, y, z."""
        signs = np.array([[(c >> a & 1) * 2 - 1 for a in range(3)] for c in range(8)], float)
        return self.load_x[k] + (signs * (self.size / 2)) @ self.load_R[k].T


def _vec(prefix: str, name: str) -> list[str]:
    return [f"{prefix}.{name}[{i}]" for i in (1, 2, 3)]


def _mat(prefix: str, name: str) -> list[str]:
    return [f"{prefix}.{name}[{i};{k}]" for i in (1, 2, 3) for k in (1, 2, 3)]


def _count(columns: set[str], template: str) -> int:
    n = 0
    while template.format(n + 1) in columns:
        n += 1
    return n


def plant_instance(columns) -> str:
    """The instance whose load position was recorded ('plant' when none was, for the messages)."""
    for c in columns:
        m = re.fullmatch(r"([^.]+)\.load\.x\[1\]", c)
        if m:
            return m[1]
    return "plant"


def required(columns, p: str) -> dict[str, list[str]]:
    """{what, as a record pattern: the column names it stands for}, for n quadrotors as recorded."""
    have = set(columns)
    n = max(_count(have, f"{p}.quad[{{}}].x[1]"), _count(have, f"{p}.cable[{{}}].q[1]"),
            _count(have, f"{p}.quad[{{}}].f"), 1)
    js = range(1, n + 1)
    return {
        f"{p}.load.x[*]": _vec(p, "load.x"),
        f"{p}.load.R[*]": _mat(p, "load.R"),
        f"{p}.quad[*].x[*]": [c for j in js for c in _vec(p, f"quad[{j}].x")],
        f"{p}.quad[*].R[*]": [c for j in js for c in _mat(p, f"quad[{j}].R")],
        f"{p}.quad[*].f": [f"{p}.quad[{j}].f" for j in js],
        f"{p}.cable[*].q[*]": [c for j in js for c in _vec(p, f"cable[{j}].q")],
        f"{p}.cable[*].l": [f"{p}.cable[{j}].l" for j in js],
        f"{p}.cable[*].tension": [f"{p}.cable[{j}].tension" for j in js],
    }


def _missing_message(csv: Path, missing: dict[str, list[str]]) -> str:
    def shown(names):
        return ", ".join(names) if len(names) <= 4 else f"{', '.join(names[:3])} and {len(names) - 3} more"
    lines = "; ".join(f"{pattern} (missing {shown(names)})" for pattern, names in missing.items())
    return (f"{csv}: cannot animate, signals not recorded: {lines}. Add these patterns to the scenario's "
            "[record] variables and run it again")


def box_size(summary: dict, p: str) -> np.ndarray:
    """The load's box edges: the run's start values of p.load.size[1..3], else the Plant's default."""
    values = summary.get("start_values", {}).get(p, {})
    size = []
    for i, default in enumerate(BOX_SIZE, 1):
        x = values.get(f"load.size[{i}]", default)
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
            raise MissingSignals(f"{p}.load.size[{i}] = {x!r} (the run's start value): must be a finite number > 0 "
                                 "(the load's edge in m)")
        size.append(float(x))
    return np.array(size)


def read_scene(results: Path, on_warning=None) -> Scene:
    """The Scene of a results folder (or of its results.csv); MissingSignals names what is not there.
    on_warning hears of a summary that cannot be read (the box is then the default) or a cut CSV row."""
    results = Path(results)
    folder = results if results.is_dir() else results.parent
    csv = folder / CSV_NAME if results.is_dir() else results
    if not results.exists():
        raise FileNotFoundError(f"no such results folder or file: {results}")
    if not csv.is_file():
        raise FileNotFoundError(f"no results file: {csv}")
    columns, data = read_results(csv, on_warning)
    p = plant_instance(columns)
    need = required(columns, p)
    at = {c: k for k, c in enumerate(columns)}
    missing = {pattern: [c for c in names if c not in at] for pattern, names in need.items()}
    missing = {pattern: names for pattern, names in missing.items() if names}
    if missing:
        raise MissingSignals(_missing_message(csv, missing))
    if len(data) == 0:
        raise MissingSignals(f"{csv}: no samples recorded")

    def cols(names, *shape):
        return data[:, [at[c] for c in names]].reshape(len(data), *shape)

    n = len(need[f"{p}.quad[*].f"])
    quad_x = cols(need[f"{p}.quad[*].x[*]"], n, 3)
    q = cols(need[f"{p}.cable[*].q[*]"], n, 3)
    length = cols(need[f"{p}.cable[*].l"], n)
    ref_names = [REF.format(i) for i in (1, 2, 3)]
    summary = load_summary(folder, on_warning) or {}
    return Scene(t=data[:, 0], load_x=cols(need[f"{p}.load.x[*]"], 3), load_R=cols(need[f"{p}.load.R[*]"], 3, 3),
                 size=box_size(summary, p), quad_x=quad_x, quad_R=cols(need[f"{p}.quad[*].R[*]"], n, 3, 3),
                 thrust=cols(need[f"{p}.quad[*].f"], n), anchor=quad_x + length[..., None] * q,
                 tension=cols(need[f"{p}.cable[*].tension"], n),
                 ref=cols(ref_names, 3) if all(c in at for c in ref_names) else None,
                 title=Path(summary.get("scenario", "")).stem)
