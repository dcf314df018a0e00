"""Fault injection for the `fmu` backend: chosen FMI calls of chosen instances fail, as if the FMU
had returned that status, to test what the master does then (tests/reliability/test_reliability_faults.py).

    with inject(Fault("fmi2DoStep", "plant", nth=3, status="error")):
        run_scenario(...)

    python -m orchestrator.testing.faults --fault plant.fmi2DoStep:3=error run scenarios/plant_hover.toml ...

Nothing in the orchestrator knows of this module: for the duration of the `with` it replaces
methods of FMPy's FMU2Slave, the class the backend drives, and has the master step in Python
(its C loop, orchestrator/stepper.py, calls the FMUs past FMPy). The nth call of that method by that
instance (counted from 1, over the whole run) does not reach the FMU and raises FMICallException
with the status, which is what FMPy raises when an FMU returns it; fmi2Instantiate fails as FMPy
reports an FMU that returns NULL. The FMU logs nothing for an injected failure. fmi2FreeInstance
returns no status in FMI 2.0, so it cannot fail.
"""
from __future__ import annotations

import argparse
import functools
import re
from dataclasses import dataclass

# FMI 2.0 function -> FMPy FMU2Slave method, for every call the master makes that has a status
CALLS = {
    "fmi2Instantiate": "instantiate",
    "fmi2SetupExperiment": "setupExperiment",
    "fmi2EnterInitializationMode": "enterInitializationMode",
    "fmi2ExitInitializationMode": "exitInitializationMode",
    **{f"fmi2{io}{t}": f"{io.lower()}{t}" for io in ("Set", "Get") for t in ("Real", "Integer", "Boolean", "String")},
    "fmi2DoStep": "doStep",
    "fmi2Terminate": "terminate",
}
RAW = ("fmi2GetReal", "fmi2SetReal")
STATUSES = {"discard": 2, "error": 3, "fatal": 4}
SPEC = re.compile(r"(?P<instance>[^.]+)\.(?P<call>\w+)(?::(?P<nth>\d+))?(?:=(?P<status>\w+))?\Z")


def fmi_name(call: str) -> str:
    """'fmi2DoStep' or FMPy's 'doStep' -> 'fmi2DoStep'; ValueError for anything else."""
    if call in CALLS:
        return call
    for fmi, method in CALLS.items():
        if call == method:
            return fmi
    raise ValueError(f"unknown FMI call {call!r}; one of {', '.join(CALLS)}")


@dataclass(frozen=True)
class Fault:
    call: str            # FMI name (fmi2DoStep) or FMPy method (doStep)
    instance: str = "*"  # instance name; "*": any
    nth: int = 1         # that instance's nth call of it fails (1: the first)
    status: str = "error"

    def __post_init__(self):
        object.__setattr__(self, "call", fmi_name(self.call))
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}; one of {', '.join(STATUSES)}")
        if self.nth < 1:
            raise ValueError(f"nth counts from 1, got {self.nth}")

    @classmethod
    def parse(cls, text: str) -> "Fault":
        """'INSTANCE.CALL[:N][=STATUS]', e.g. 'plant.fmi2DoStep:3=discard' or '*.terminate'."""
        m = SPEC.match(text)
        if not m:
            raise ValueError(f"fault {text!r}: expected INSTANCE.CALL[:N][=STATUS], e.g. plant.fmi2DoStep:3=error")
        return cls(m["call"], m["instance"], int(m["nth"] or 1), m["status"] or "error")


class inject:
    """Context manager: the faults happen while it is open; `fired` lists (instance, call, nth) that did."""

    def __init__(self, *faults: Fault):
        self.faults = faults
        self.counts: dict[tuple[str, str], int] = {}
        self.fired: list[tuple[str, str, int]] = []
        self._saved: dict[str, object] = {}

    @staticmethod
    def _target(call: str):
        """(class, attribute) to wrap: FMU2Slave's method, or for Reals FMPy's C-call method itself,
        which the FMU backend calls directly on value-reference arrays (fmpy's getReal goes through it)."""
        from fmpy.fmi2 import FMU2Slave, _FMU2
        if call in RAW:
            return _FMU2, call
        return FMU2Slave, CALLS[call]

    def __enter__(self) -> "inject":
        from .. import algorithm
        # the master's C loop calls the FMUs past FMPy: step in Python, where the faults are
        self._compiled, algorithm.COMPILED = algorithm.COMPILED, False
        for call in {f.call for f in self.faults}:
            cls, method = self._target(call)
            self._saved[(cls, method)] = cls.__dict__.get(method)
            setattr(cls, method, self._wrap(call, getattr(cls, method)))
        return self

    def __exit__(self, *exc) -> None:
        for (cls, method), original in self._saved.items():
            if original is None:
                delattr(cls, method)  # it was inherited
            else:
                setattr(cls, method, original)
        self._saved.clear()
        from .. import algorithm
        algorithm.COMPILED = self._compiled

    def _due(self, instance: str, call: str) -> Fault | None:
        key = (instance, call)
        self.counts[key] = n = self.counts.get(key, 0) + 1
        for f in self.faults:
            if f.call == call and f.instance in ("*", instance) and f.nth == n:
                self.fired.append((instance, call, n))
                return f
        return None

    def _wrap(self, call: str, original):
        from fmpy.fmi1 import FMICallException

        @functools.wraps(original)
        def wrapper(fmu, *args, **kwargs):
            fault = self._due(fmu.instanceName, call)
            if fault is None:
                return original(fmu, *args, **kwargs)
            if call == "fmi2Instantiate":
                raise Exception("Failed to instantiate model")  # what FMPy raises for a NULL instance
            raise FMICallException(call, STATUSES[fault.status])

        return wrapper


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m orchestrator.testing.faults", description="Run the quadload command "
                                 "with injected FMI failures (fmu backend), e.g. --fault plant.fmi2DoStep:3=error run "
                                 "scenarios/plant_hover.toml")
    ap.add_argument("--fault", action="append", default=[], metavar="INSTANCE.CALL[:N][=STATUS]",
                    help=f"CALL: {', '.join(CALLS)}; N: which call of that instance (default 1); "
                         f"STATUS: {', '.join(STATUSES)} (default error); INSTANCE '*': any. Repeatable")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="the quadload command line, e.g. run SCENARIO ...")
    args = ap.parse_args(argv)
    try:
        faults = [Fault.parse(f) for f in args.fault]
    except ValueError as e:
        ap.error(str(e))
    from ..app.cli import main as quadload
    with inject(*faults):
        return quadload(args.command)


if __name__ == "__main__":
    from ..leave import entry
    entry(main)
