"""Sweep files (TOML): one base scenario, the settings to vary, every case its own co-simulation.

    description = "..."
    title = "..."                         # the study report's title (default: "Timescale-separation study")
    base = "paper_nominal.toml"          # relative to the sweep file
    backend = "fmu"                       # or "direct"
    [set]                                 # --set assignments of every case
    stop_time = 10.0
    [grid]                                # every combination of these axes
    "plant.cable.eps" = [0.1, 0.01]       #   key = a --set key, values = its values
    gain = [{ value = 1, "ctrl.k_x" = 20.0, "ctrl.k_v" = 20.0 }]  # an axis setting several keys together
    [[cases]]                             # further cases, each on its own
    name = "reduced"
    set = { "instances.plant.model" = "PlantReduced" }
    [quick]                               # --quick: replaces entries of set, grid (per axis) and cases
    [study]                               # what `quadload study` makes of the results (orchestrator/study/analysis.py)

A case's folder name is a hash of what determines its result (base scenario text, backend, settings),
so a re-run reuses exactly the finished cases and nothing else. See docs/study.md.
"""
from __future__ import annotations

import collections
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import ScenarioError
from ..scenario import read_text_file, read_toml

BACKENDS = ("fmu", "direct")
TOP = {"description": "free text", "title": "the study report's title (default: 'Timescale-separation study')",
       "base": "base scenario file, relative to the sweep file",
       "backend": f"one of {BACKENDS} (default fmu)", "set": "table: --set key -> value, for every case",
       "grid": "table: axis -> list of values (all combinations)", "cases": "array of tables with name and set",
       "quick": "table with set, grid, cases, study replacing the full ones for --quick", "study": "table: the analysis"}
CASE = {"name": "unique name of the case", "set": "table: --set key -> value"}
QUICK = {"set": TOP["set"], "grid": TOP["grid"], "cases": TOP["cases"], "study": "table of [study] keys to replace"}


@dataclass(frozen=True)
class Case:
    name: str
    labels: tuple[tuple[str, object], ...]  # (axis, value) of grid cases; () for named cases
    assignments: tuple[str, ...]  # --set texts, the sweep's fixed ones first
    key: str  # folder name: a hash of base scenario, backend and assignments

    def label(self, axis: str, default=None):
        return dict(self.labels).get(axis, default)


@dataclass(frozen=True)
class Sweep:
    path: Path
    description: str
    base: Path
    backend: str
    cases: tuple[Case, ...]
    study: dict
    quick: bool
    title: str = ""

    @property
    def name(self) -> str:
        return self.path.stem

    def case(self, name: str) -> Case:
        for c in self.cases:
            if c.name == name:
                return c
        raise ScenarioError(str(self.path), "study", f"no case named '{name}'; cases: "
                            + ", ".join(c.name for c in self.cases))


def toml_value(value) -> str:
    """A value as TOML text, as --set reads it back (floats exactly, via repr)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"not a --set value: {value!r}")


def _settable(value) -> bool:
    if isinstance(value, list):
        return bool(value) and all(_settable(v) for v in value)
    return isinstance(value, (bool, int, str)) or isinstance(value, float) and math.isfinite(value)


def _assignments(file: str, where: str, table) -> list[str]:
    if not isinstance(table, dict):
        raise ScenarioError(file, where, "must be a table of --set key = value")
    out = []
    for key, value in table.items():
        if not _settable(value):
            raise ScenarioError(file, f"{where}.{key}", f"must be a finite number, boolean, string or array, got {value!r}")
        out.append(f"{key}={toml_value(value)}")
    return out


def _axis(file: str, name: str, values) -> list[tuple[object, list[str]]]:
    """(label, assignments) for each value of one grid axis."""
    where = f"grid.{name}"
    if not isinstance(values, list) or not values:
        raise ScenarioError(file, where, "must be a non-empty list of values")
    out = []
    for k, v in enumerate(values):
        if isinstance(v, dict):
            if "value" not in v or not _settable(v["value"]):
                raise ScenarioError(file, f"{where}[{k}]", "a table needs 'value' (the axis label) and --set keys")
            out.append((v["value"], _assignments(file, f"{where}[{k}]", {a: x for a, x in v.items() if a != "value"})))
        elif _settable(v):
            out.append((v, [f"{name}={toml_value(v)}"]))
        else:
            raise ScenarioError(file, f"{where}[{k}]", f"must be a finite number, boolean, string, array or table, got {v!r}")
    labels = [json.dumps(label) for label, _ in out]
    if len(set(labels)) != len(labels):
        raise ScenarioError(file, where, "values (labels) must be distinct")
    return out


def _table(file: str, data: dict, key: str, allowed: dict | None = None, within: str = "") -> dict:
    """data[key] (default {}), a table; with `allowed`, of those keys only. `within`: its parent's key."""
    where = f"{within}.{key}" if within else key
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ScenarioError(file, where, f"must be a table ({TOP.get(key, '')})")
    unknown = [k for k in value if allowed is not None and k not in allowed]
    if unknown:
        raise ScenarioError(file, f"{where}.{unknown[0]}", f"unknown key; allowed here: {', '.join(allowed)}")
    return value


def _case_key(base_hash: str, backend: str, assignments: list[str]) -> str:
    blob = json.dumps({"base": base_hash, "backend": backend, "set": assignments}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_sweep(path: Path | str, quick: bool = False, backend: str | None = None) -> Sweep:
    """Read and check a sweep file; `quick` applies its [quick] table; `backend` replaces its backend."""
    path = Path(path)
    file = str(path)
    data = read_toml(path, "sweep")
    unknown = [k for k in data if k not in TOP]
    if unknown:
        raise ScenarioError(file, unknown[0], f"unknown key; allowed: {', '.join(TOP)}")
    if not isinstance(data.get("base"), str):
        raise ScenarioError(file, "base", "is required: the base scenario file, relative to the sweep file")
    base = (path.parent / data["base"]).resolve()
    try:
        base_hash = hashlib.sha256(read_text_file(base, "scenario").encode()).hexdigest()
    except ScenarioError as e:
        raise ScenarioError(file, "base", f"cannot read the base scenario: {e}") from None
    backend = backend or data.get("backend", "fmu")
    if backend not in BACKENDS:
        raise ScenarioError(file, "backend", f"must be one of {BACKENDS}, got {backend!r}")

    fixed, grid, cases = dict(_table(file, data, "set")), dict(_table(file, data, "grid")), data.get("cases", [])
    study = dict(_table(file, data, "study"))
    if quick:
        q = _table(file, data, "quick", QUICK)
        fixed.update(_table(file, q, "set", within="quick"))
        grid.update(_table(file, q, "grid", within="quick"))
        study.update(_table(file, q, "study", within="quick"))
        cases = q.get("cases", cases)
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise ScenarioError(file, "cases", "must be an array of tables: [[cases]] name = ..., set = {...}")
    common = _assignments(file, "set", fixed)

    out: list[Case] = []
    for k, c in enumerate(cases):
        bad = [x for x in c if x not in CASE]
        if bad or not isinstance(c.get("name"), str) or not c["name"]:
            raise ScenarioError(file, f"cases[{k}]", f"needs a name and a set table; allowed keys: {', '.join(CASE)}")
        a = common + _assignments(file, f"cases[{k}].set", c.get("set", {}))
        out.append(Case(c["name"], (), tuple(a), _case_key(base_hash, backend, a)))
    axes = [(name, _axis(file, name, values)) for name, values in grid.items()]
    if axes:
        for combo in itertools.product(*(values for _, values in axes)):
            labels = tuple((name, label) for (name, _), (label, _) in zip(axes, combo))
            a = common + [s for _, sets in combo for s in sets]
            name = ", ".join(f"{n}={toml_value(v)}" for n, v in labels)
            out.append(Case(name, labels, tuple(a), _case_key(base_hash, backend, a)))
    if not out:
        raise ScenarioError(file, "grid", "the sweep has no cases: give a [grid] or [[cases]]")
    counts = collections.Counter(c.name for c in out)
    dup = next((n for n, k in counts.items() if k > 1), None)
    if dup is not None:
        raise ScenarioError(file, "cases", f"two cases are named '{dup}'")
    title = data.get("title", "")
    if not isinstance(title, str):
        raise ScenarioError(file, "title", f"must be a string: the study report's title, got {title!r}")
    return Sweep(path, str(data.get("description", "")), base, backend, tuple(out), study, quick, title)
