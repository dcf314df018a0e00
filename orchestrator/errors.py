"""The orchestrator's errors: each names where the problem is, so the CLI can print one line."""
from __future__ import annotations

from components.errors import QuadloadError


class ScenarioError(QuadloadError, ValueError):
    """A scenario that cannot run as written: `where` is the file (or --set) and `key` the entry."""

    def __init__(self, where: str, key: str, message: str):
        self.where, self.key = where, key
        super().__init__(f"{where}: {key}: {message}" if key else f"{where}: {message}")


class SimulationError(QuadloadError, RuntimeError):
    """A run that stopped: which instance, which FMI call or variable, at what simulated time."""

    def __init__(self, instance: str, what: str, detail: str = "", time: float | None = None):
        self.instance, self.what, self.detail, self.time = instance, what, detail, time
        at = "" if time is None else f" at t = {time!r} s"
        super().__init__(f"instance '{instance}': {what}{at}" + (f": {detail}" if detail else ""))

    def at(self, time: float) -> "SimulationError":
        """The same error, stamped with the simulated time (the backends do not know it)."""
        return self if self.time is not None else SimulationError(self.instance, self.what, self.detail, time)
