"""Jacobi, libcosim's fixed-step rule: every instance due at m steps on the values of before m.

A connection transfers only at base steps m with m % lcm(n_S, n_T) == 0 (its feed's period),
taking the source's output at m; for n_S | n_T or n_T | n_S that is the source's latest output
labelled <= m.
"""
from __future__ import annotations

from ..stepper import JACOBI


class Jacobi:
    name = "jacobi"
    stepper = JACOBI

    @staticmethod
    def transfers(feed, m: int) -> bool:
        return m % feed.period == 0

    @staticmethod
    def step(master, due, m: int, t: float) -> None:
        staged = [(run, master._inputs(run, m)) for run in due]
        for run, values in staged:
            master._advance(run, m, t, values)
