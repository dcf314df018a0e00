"""Simulated time as integer ticks of 1 ns, so 80000 steps of 0.5 ms end at exactly 40 s.

Seconds reach the FMUs as `ticks / 1e9`: two exact integers divided once, i.e. the double nearest
to the decimal value, with no drift from repeated addition.
"""
from __future__ import annotations

import math
from fractions import Fraction

TICKS_PER_SECOND = 10**9


def to_ticks(seconds: float | int) -> int:
    """Exact ticks of a time written in decimal (0.0005 -> 500000); ValueError if not whole ns."""
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not math.isfinite(seconds):
        raise ValueError(f"must be a finite number of seconds, got {seconds!r}")
    # repr gives the shortest decimal that reads back as this double: the number the user wrote
    ticks = Fraction(repr(seconds)) * TICKS_PER_SECOND
    if ticks.denominator != 1:
        raise ValueError(f"{seconds!r} s is not a whole number of nanoseconds")
    return int(ticks)


def to_seconds(ticks: int) -> float:
    return ticks / TICKS_PER_SECOND
