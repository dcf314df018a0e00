"""Coupling schemes: when a connection transfers, and in what order the instances due at a base step
take their inputs and step. One module per scheme; a scheme is an object with

    name           the scenario's `coupling` value
    stepper        how the master's C loop (orchestrator/stepper.c) runs it: one of its COUPLING
                   codes, or None, and then the master steps in Python
    transfers(feed, m)     whether a connection takes its source's latest output at base step m
    step(master, due, m, t)  step the instances `due` at base step m (t seconds) with the master's
                   _inputs(run, m) and _advance(run, m, t, values)

and adding one is a module here and a line in SCHEMES.
"""
from __future__ import annotations

from .gauss_seidel import GaussSeidel
from .jacobi import Jacobi

SCHEMES = {s.name: s for s in (GaussSeidel(), Jacobi())}
