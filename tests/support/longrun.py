"""The long hover runs of reliability/test_reliability_longrun.py, importable by the child process that
traces them."""
from __future__ import annotations

import time
import tracemalloc

from orchestrator.observers import Observer
from orchestrator.run import run_scenario

from support.scenarios import SCENARIOS


# Disturbed, so that the bodies turn and the cables swing (the plain hover is an exact equilibrium:
# R = I and q = -e3 to the last bit, which would test nothing): the load spins, the quadrotors yaw,
# cable 1 starts 3 mm longer.
EXCITED = ["plant.init.load.Omega=[0.2, -0.1, 0.3]", "plant.init.quad[*].Omega=[0.0, 0.0, 0.5]",
           "plant.init.cable[1].l=1.003"]
RECORD = ('record.variables=["plant.load.x[*]", "plant.load.R[*]", "plant.cable[*].q[*]", "plant.quad[*].R[*]", '
          '"plant.cable[*].tension"]')


def hover(tmp_path, backend, seconds, interval, fmus, observers=()):
    began = time.perf_counter()
    r = run_scenario(SCENARIOS / "plant_hover.toml", tmp_path / backend, [f"stop_time={seconds}", RECORD,
                     f"record.interval={interval}", *EXCITED], backend, fmus, observers=observers)
    assert r.status == "ok", r.error
    return r, time.perf_counter() - began


class Snapshots(Observer):
    """tracemalloc snapshots at `after` of the run (past the warm-up) and at its end. Their difference
    leaves out what the CSV writer holds: its rows wait in memory for a write every 0.5 s of wall
    time, a bounded buffer whose size depends on the machine's speed, not a growth."""

    def __init__(self, after: float):
        self.after = after

    def start(self, columns, types, start_time, stop_time):
        self.at, self.samples, self.first = start_time + self.after * (stop_time - start_time), 0, None

    def sample(self, time, row):
        self.samples += 1
        if self.first is None and time >= self.at:
            self.first = tracemalloc.take_snapshot()

    def finish(self, status):
        self.last = tracemalloc.take_snapshot()

    def growth(self) -> int:
        writer = [tracemalloc.Filter(False, "*/orchestrator/results.py")]
        return sum(s.size_diff for s in self.last.filter_traces(writer).compare_to(
            self.first.filter_traces(writer), "filename"))
