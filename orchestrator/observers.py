"""Observers watch a run apart from the algorithm: the master calls them, they never steer it.

    start(columns, types, start_time, stop_time)   once, after initialisation
    sample(time, row)                               at t0, every record interval and at the end
    finish(status)                                  once, whatever happened ("ok" or "failed")
An observer may raise SimulationError in sample() to stop the run (FiniteGuard does).
"""
from __future__ import annotations

import math
import operator

from .errors import SimulationError


class Observer:
    def start(self, columns: list[str], types: list[str], start_time: float, stop_time: float) -> None:
        pass

    def sample(self, time: float, row: list) -> None:
        pass

    def finish(self, status: str) -> None:
        pass


class FiniteGuard(Observer):
    """Stops the run at the first NaN or Inf in a recorded real value, naming instance and variable."""

    def start(self, columns, types, start_time, stop_time):
        self.reals = [(k, c) for k, (c, t) in enumerate(zip(columns, types)) if t == "Real"]
        ks = [k for k, _ in self.reals]
        self._pick = (lambda row: [row[k] for k in ks]) if len(ks) < 2 else operator.itemgetter(*ks)

    def sample(self, time, row):
        # their sum is finite unless one of them is not (or it overflows: then the look below finds none)
        if math.isfinite(sum(self._pick(row))):
            return
        for k, column in self.reals:
            if not math.isfinite(row[k]):
                instance, _, variable = column.partition(".")
                raise SimulationError(instance, f"recorded value {variable} is {row[k]!r}", time=time)
