"""Long runs keep the invariants and a flat memory use.

Fast (default suite): the plant near hover (disturbed) for 60 s simulated at 1 ms with the direct backend
(60000 steps, about 4 s of wall time with the compiled kernels; 40 s before them, when this ran 20 s
and the 60 s run was slow), and 30 s through the FMU (5 s before), with the resident set size (RSS)
sampled at every record.
Slow (`pytest -m slow`, run by hand): 600 s of hover at the multi-rate default
(scenarios/multirate_default.toml with the reference set to hover), per backend; Python allocations
through the FMU with tracemalloc. Each prints its figures (pytest -s).
"""
from __future__ import annotations

import os
import time
import tracemalloc

import numpy as np
import pytest
from fmpy.util import read_csv

from fmus.registry import FMUS
from orchestrator.observers import Observer
from orchestrator.run import run_scenario
from orchestrator.scenario import load_scenario

from support.scenarios import SCENARIOS
from support.longrun import RECORD, hover

TOL = 1e-9
PAGE = os.sysconf("SC_PAGE_SIZE")
MiB = 2**20


class Memory(Observer):
    """RSS (from /proc/self/statm) and, if tracing, tracemalloc's current size, at every sample, into
    an array allocated at the start: the observer itself does not grow while it measures."""

    def __init__(self, interval: float):
        self.interval = interval

    def start(self, columns, types, start_time, stop_time):
        self.table = np.zeros((round((stop_time - start_time) / self.interval) + 2, 3))
        self.n = 0
        self.statm = open("/proc/self/statm", "rb", buffering=0)

    def sample(self, time, row):
        self.statm.seek(0)
        rss = int(self.statm.read().split()[1]) * PAGE
        traced = tracemalloc.get_traced_memory()[0] if tracemalloc.is_tracing() else 0
        self.table[self.n] = time, rss, traced
        self.n += 1

    def finish(self, status):
        self.statm.close()
        self.samples = self.table[:self.n]

    def growth(self, column: int, after: float = 0.25) -> int:
        """Bytes gained from `after` of the run (past the warm-up: imports, first allocations) to its end."""
        s = self.samples
        return int(s[-1, column] - s[int(after * (len(s) - 1)), column])


def invariants(csv, n: int = 4) -> dict:
    """Worst | |q_j| - 1 | and worst max |R^T R - I| (load and quadrotors) over the recorded rows."""
    res = read_csv(csv)
    q = np.stack([np.column_stack([res[f"plant.cable[{j}].q[{i}]"] for i in (1, 2, 3)]) for j in range(1, n + 1)])
    out = {"cable |q| - 1": float(np.max(np.abs(np.linalg.norm(q, axis=2) - 1.0)))}
    for body in ["load"] + [f"quad[{j}]" for j in range(1, n + 1)]:
        R = np.stack([res[f"plant.{body}.R[{i};{k}]"] for i in (1, 2, 3) for k in (1, 2, 3)], axis=1).reshape(-1, 3, 3)
        err = np.max(np.abs(np.einsum("tji,tjk->tik", R, R) - np.eye(3)))
        out[f"{body}.R orthonormality"] = float(err)
    out["rows"] = len(res)
    out["final time"] = float(res["time"][-1])
    return out


def report(name, figures):
    print(f"\n{name}: " + ", ".join(f"{k} = {v:.3g}" if isinstance(v, float) else f"{k} = {v}"
                                    for k, v in figures.items()))


def test_60_s_of_hover_keeps_the_invariants_and_the_memory_flat(tmp_path, registered_fmus):
    mem = Memory(0.1)
    r, wall = hover(tmp_path, "direct", 60, 0.1, registered_fmus, [mem])
    inv = invariants(r.csv)
    growth = mem.growth(1)
    report("hover 60 s direct", {**inv, "wall s": wall, "RSS MiB": mem.samples[-1, 1] / MiB,
                                 "RSS growth after 15 s, kB": growth / 1e3})
    assert inv["final time"] == 60.0 and inv["rows"] == 601
    assert inv["load.R orthonormality"] > 0  # it did turn: the check is not vacuous
    assert all(v <= TOL for k, v in inv.items() if "|q|" in k or "orthonormality" in k), inv
    assert growth < 0.5 * MiB  # measured: about 20 kB (RSS moves in 4 kB pages)
    assert r.summary["metrics"]["instances"]["plant"]["steps"] == 60000


def test_30_s_through_the_fmu_keeps_the_memory_flat(tmp_path, registered_fmus):
    mem = Memory(0.05)
    r, wall = hover(tmp_path, "fmu", 30, 0.05, registered_fmus, [mem])
    inv = invariants(r.csv)
    growth = mem.growth(1)
    report("hover 30 s fmu", {**inv, "wall s": wall, "RSS MiB": mem.samples[-1, 1] / MiB,
                              "RSS growth after 7.5 s, kB": growth / 1e3})
    assert inv["final time"] == 30.0 and inv["rows"] == 601
    assert all(v <= TOL for k, v in inv.items() if "|q|" in k or "orthonormality" in k), inv
    assert growth < 0.5 * MiB  # measured: 0 to 12 kB


TRACED = """
import sys, tracemalloc
from pathlib import Path
sys.path[:0] = [{root!r}, {tests!r}]
from support.longrun import Snapshots, hover
snaps = Snapshots(0.25)
tracemalloc.start()
r, wall = hover(Path({out!r}), "fmu", {seconds}, 0.05, Path({fmus!r}), [snaps])
tracemalloc.stop()
print(snaps.growth(), snaps.samples)
"""


@pytest.mark.slow
def test_python_allocations_do_not_grow_through_the_fmu(tmp_path, registered_fmus):
    """tracemalloc counts every Python allocation, the FMU's included (pythonfmu runs it in the host's
    interpreter), but makes the run about four times slower. In a subprocess: with tracemalloc on,
    one such process of 17 aborted at exit with glibc's "corrupted double-linked list"
    (docs/reliability.md), which the exit status shows here instead of killing pytest."""
    import subprocess
    import sys
    from support.build import ROOT
    seconds = 8
    steps = round(0.75 * seconds / 1e-3)    # measured from a quarter of the run on, at the 1 ms step
    code = TRACED.format(root=str(ROOT), tests=str(ROOT / "tests"), out=str(tmp_path), fmus=str(registered_fmus),
                         seconds=seconds)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    growth, samples = map(int, r.stdout.split()[-2:])
    report(f"hover {seconds} s fmu, tracemalloc", {f"traced growth over {steps} steps, B": growth,
                                                   "B per step": growth / steps})
    assert growth < steps * 10, growth  # measured: a few kB


# -- slow: run by hand ------------------------------------------------------------------------------
MULTIRATE = SCENARIOS / "multirate_default.toml"
# The load starts at rest at [1.5, 2.5, 2.5] (the scenario's init.load.x): the controllers first
# bring it 5 cm over to the set-point, then hold it there (a hover from rest at the set-point would
# stay an exact equilibrium, R = I to the last bit, and test nothing). Larger disturbances (a 0.3 m
# step, an initial spin of 0.05 rad/s) make the multi-rate loop diverge within a second, and so does
# the scenario as it is (paper trajectory) at t = 1.48 s: see docs/reliability.md.
CENTER = [1.55, 2.5, 2.5]
DISTURBED = []


def _controllers_missing():
    return sorted({i.model for i in load_scenario(MULTIRATE).instances} - set(FMUS))


REF, CTRL = (next(i.name for i in load_scenario(MULTIRATE).instances if i.model == m)
             for m in ("Reference", "LoadController"))
HOVER_REFERENCE = [f"{REF}.trajectory=hover", f"{REF}.center={CENTER}", *DISTURBED]
MULTIRATE_RECORD = RECORD[:-1] + f', "{CTRL}.ctrl.e_x[*]"]'  # the scenario's [metrics] needs e_x


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["fmu", "direct"])
def test_600_s_of_hover_at_the_multirate_default(tmp_path, registered_fmus, backend):
    """About 14 minutes (direct; 20 s took 27 s) or more (fmu) per backend; `-k 'multirate and fmu'` runs one."""
    missing = _controllers_missing()
    if missing:
        pytest.skip(f"FMUs not registered yet: {', '.join(missing)}")
    mem = Memory(0.5)
    began = time.perf_counter()
    r = run_scenario(MULTIRATE, tmp_path / backend, ["stop_time=600", *HOVER_REFERENCE, MULTIRATE_RECORD,
                                                     "record.interval=0.5"],
                     backend, registered_fmus, observers=[mem])
    wall = time.perf_counter() - began
    assert r.status == "ok", r.error
    inv = invariants(r.csv)
    res = read_csv(r.csv)
    drift = float(np.max(np.abs(np.column_stack([res[f"plant.load.x[{i}]"] for i in (1, 2, 3)])[len(res) // 2:]
                                - CENTER)))
    report(f"multirate hover 600 s {backend}", {**inv, "wall s": wall, "RSS MiB": mem.samples[-1, 1] / MiB,
                                                "RSS growth after 150 s, kB": mem.growth(1) / 1e3,
                                                "max |x - center| over the 2nd half, m": drift,
                                                "warnings": len(r.summary["warnings"])})
    assert inv["final time"] == 600.0
    assert all(v <= TOL for k, v in inv.items() if "|q|" in k or "orthonormality" in k), inv
    assert mem.growth(1) < 2 * MiB
    assert drift < 0.1  # it does hover
