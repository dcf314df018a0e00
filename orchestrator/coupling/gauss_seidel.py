"""Gauss-Seidel: an input gets its source's latest outputs at the moment its instance steps.

Instances due at a base step m step one after the other in the dependency order (sources before
the feedthrough instances they feed), so a source earlier in the order has already stepped at m,
and a slower source shows the output of its step that ends after m (labelled in the future).
"""
from __future__ import annotations

from ..stepper import GAUSS_SEIDEL


class GaussSeidel:
    name = "gauss-seidel"
    stepper = GAUSS_SEIDEL

    @staticmethod
    def transfers(feed, m: int) -> bool:
        return True

    @staticmethod
    def step(master, due, m: int, t: float) -> None:
        for run in due:
            master._advance(run, m, t, master._inputs(run, m))
