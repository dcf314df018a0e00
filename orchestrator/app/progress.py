"""A one-line progress bar on a terminal: simulated time, wall time, estimated time left."""
from __future__ import annotations

import sys
import time as clock

from ..observers import Observer


def draw(stream, done: float, what: str, wall: float, width: int = 30, end: str = "") -> None:
    eta = wall * (1 - done) / done if done > 0 else float("nan")
    bar = "#" * int(done * width)
    stream.write(f"\r[{bar:<{width}}] {what}  wall {wall:.1f} s  ETA {eta:.1f} s {end}")
    stream.flush()


class CaseBar:
    """The same bar over the cases of a sweep: on_progress(sweep, done, total, failed, wall)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr

    def __call__(self, sweep: str, done: int, total: int, failed: int, wall: float) -> None:
        draw(self.stream, done / total if total else 1.0, f"{sweep}: {done}/{total} cases, {failed} failed", wall,
             end="\n" if done == total else "")


class ProgressBar(Observer):
    def __init__(self, stream=None, width: int = 30, every: float = 0.2):
        self.stream = stream or sys.stderr
        self.width, self.every = width, every
        self.began = None

    def start(self, columns, types, start_time, stop_time):
        self.t0, self.t1 = start_time, stop_time
        self.began = self.shown = clock.monotonic()

    def sample(self, time, row):
        now = clock.monotonic()
        if now - self.shown >= self.every or time >= self.t1:
            self.shown = now
            self._draw(time, now - self.began)

    def _draw(self, time, wall):
        done = (time - self.t0) / (self.t1 - self.t0) if self.t1 > self.t0 else 1.0
        draw(self.stream, done, f"{time:.3f}/{self.t1:g} s", wall, self.width)

    def finish(self, status):
        if self.began is None:
            return
        self.stream.write("\n")
        self.stream.flush()
