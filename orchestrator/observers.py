"""Observers watch a run apart from the algorithm: the master calls them, they never steer it.

    start(columns, types, start_time, stop_time)   once, after initialisation
    sample(time, row)                               at t0, every record interval and at the end
    finish(status)                                  once, whatever happened ("ok" or "failed")
An observer may raise SimulationError in sample() to stop the run (FiniteGuard does).
"""
from __future__ import annotations

from .errors import SimulationError
from .picking import finite_check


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
        self.columns = columns
        self._bad = finite_check([k for k, t in enumerate(types) if t == "Real"])

    def sample(self, time, row):
        k = self._bad(row)
        if k is not None:
            instance, _, variable = self.columns[k].partition(".")
            raise SimulationError(instance, f"recorded value {variable} is {row[k]!r}", time=time)
