"""What libcosim's fixed-step algorithm, which couples Jacobi, makes of a scenario that couples otherwise:
its first second run here under Jacobi, with the native models in this process (the direct backend),
and whether it stayed finite. A scenario stable under Gauss-Seidel may not be under Jacobi (the inputs
one step older): the circle scenario's elastic plant goes non-finite at 0.11 s, as in libcosim."""
from __future__ import annotations

import dataclasses
import math

from ..algorithm import Master
from ..backends import make_backend
from ..errors import SimulationError
from ..failure import headline
from ..manipulators import Overrides
from ..observers import FiniteGuard
from ..structure import build_structure
from ..timebase import to_seconds, to_ticks

TRIAL_SECONDS = 1.0


def jacobi_trial(structure) -> str:
    """'... stays finite under Jacobi' or '... does not under Jacobi: <what failed, when>'."""
    sc = structure.scenario
    steps = math.lcm(*(i.step for i in structure.instances))
    length = min(sc.stop - sc.start, to_ticks(TRIAL_SECONDS)) // steps * steps
    if length == 0:
        return "it is too short for a Jacobi trial here"
    trial = dataclasses.replace(sc, coupling="jacobi", stop=sc.start + length)
    st = build_structure(trial, {spec.model: structure.instance(spec.name).model for spec in sc.instances})
    host, slaves, span = make_backend("direct", trial), {}, f"its first {to_seconds(length):g} s"
    try:
        for inst in st.instances:
            slaves[inst.name] = host.instantiate(inst.model, inst.name, inst.values)
        master = Master(st, slaves, [FiniteGuard()], [Overrides(st.overrides)])
        master.initialize()
        master.run()
        return f"{span} coupled Jacobi here (the native models) stay finite"
    except SimulationError as e:
        return f"{span} coupled Jacobi here (the native models) do not stay finite: {headline(st, e)}"
    finally:
        for slave in reversed(list(slaves.values())):
            slave.close()
        host.close()
