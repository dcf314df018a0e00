"""The one interface every steppable component offers to a master.

A block owns a flat table of values keyed by interface name. Parameters and inputs
are written into it; `initialize` validates parameters and builds the model;
`do_step` advances from t to t + h and refreshes the outputs in the table (from the inputs
present at the call). A block with direct
feedthrough (outputs depend on inputs at the same instant: the controllers) also implements
`evaluate`, which `get` calls when an input changed since the outputs were last computed, so a
Gauss-Seidel master sees y(t) = g(x(t), u(t)) without stepping.
The FMU adapter and the orchestrator's in-process backend both drive blocks
through exactly these calls, which is why their results are identical.
"""
from __future__ import annotations

import copy
import math
import operator
from typing import Any, Callable

from .errors import NumericalError, ParameterError, QuadloadError
from .interface import Interface


class CallingSequenceError(QuadloadError):
    """A call that the block's life cycle does not allow at this point."""


class Block:
    interface: Interface

    def __init__(self):
        self.values: dict[str, Any] = {v.name: v.start for v in self.interface.variables}
        self._causality = {v.name: v.causality for v in self.interface.variables}
        self.initialized = False
        self.stepped = False            # a step has completed: the inputs come from the sources now
        self._stale = False
        self._told_not_yet = False      # the warning of `not_yet_valid`, once per instance
        self.warnings: list[str] = []   # drained by the host after each call (FMI log, or the master)

    # -- values -----------------------------------------------------------------
    def set(self, name: str, value) -> None:
        causality = self._causality.get(name)
        if causality is None:
            raise ParameterError(name, f"no such variable in {self.interface.model_name}")
        if causality == "output":
            raise CallingSequenceError(f"{name} is an output of {self.interface.model_name}; it cannot be set")
        if causality == "parameter" and self.initialized:
            raise CallingSequenceError(f"parameter {name} cannot change after initialisation")
        self.values[name] = value
        if causality == "input":
            self._stale = True

    def get(self, name: str):
        if self._stale and self.initialized and self.interface.feedthrough:
            self._stale = False
            self.evaluate()
        try:
            return self.values[name]
        except KeyError:
            raise ParameterError(name, f"no such variable in {self.interface.model_name}") from None

    # -- bulk access: what a master does every step, checked once per name list ---------------
    def writer(self, names: list[str]) -> Callable[[list], None]:
        """A function that sets `names` to the values it is given, as `set` would one by one.

        The names are checked now (unknown or output: the error `set` raises); a parameter among
        them is refused at the call once the block is initialised."""
        kinds = []
        for name in names:
            causality = self._causality.get(name)
            if causality is None:
                raise ParameterError(name, f"no such variable in {self.interface.model_name}")
            if causality == "output":
                raise CallingSequenceError(f"{name} is an output of {self.interface.model_name}; it cannot be set")
            kinds.append(causality)
        names = list(names)
        parameter = next((n for n, k in zip(names, kinds) if k == "parameter"), None)
        has_input = "input" in kinds

        def write(values) -> None:
            if parameter is not None and self.initialized:
                raise CallingSequenceError(f"parameter {parameter} cannot change after initialisation")
            self.values.update(zip(names, values))
            if has_input:
                self._stale = True
        return write

    def reader(self, names: list[str], cast: Callable | None = None) -> Callable[[], list]:
        """A function returning the values of `names` as a list, as `get` would one by one;
        `cast` (e.g. float) is applied to each in the same pass."""
        for name in names:
            if name not in self._causality:
                raise ParameterError(name, f"no such variable in {self.interface.model_name}")
        if not names:
            return list
        pick = operator.itemgetter(*names)
        one = len(names) == 1

        def read() -> list:
            if self._stale and self.initialized and self.interface.feedthrough:
                self._stale = False
                self.evaluate()
            got = pick(self.values)
            if one:
                return [got if cast is None else cast(got)]
            return list(got) if cast is None else list(map(cast, got))
        return read

    def param_vector(self, names) -> list[float]:
        """Real parameters by name, rejecting NaN/Inf with the parameter's name."""
        out = []
        for n in names:
            x = float(self.values[n])
            if not math.isfinite(x):
                raise ParameterError(n, f"must be a finite number, got {x}")
            out.append(x)
        return out

    def warn(self, text: str) -> None:
        """Something the user should know that does not stop the run (e.g. a cable in compression)."""
        self.warnings.append(text)

    def drain_warnings(self) -> list[str]:
        out, self.warnings = self.warnings, []
        return out

    def not_yet_valid(self, problem: str | None, fallback: str) -> bool:
        """Whether to output the fallback command because an input is not valid yet.

        Until the block's first step has completed (initialisation and the step from the start
        time), an input off its manifold (a zero cable direction, a zero matrix for a rotation) is
        taken for a connector that no source value has reached yet: a host may start every
        connector at 0.0 (FMPy's SSP runner does). The block then gives `fallback` and warns once.
        After the first step the inputs are its sources' outputs, and the same problem is a
        NumericalError. `problem` None: the inputs are valid."""
        if problem is None:
            return False
        model = self.interface.model_name
        if self.stepped:
            raise NumericalError(f"{model}: {problem}")
        if not self._told_not_yet:
            self._told_not_yet = True
            self.warn(f"{model}: {problem} before the first step completed, taken for an input not set yet; "
                      f"{fallback} until it is valid (from the second step on, this is an error)")
        return True

    # -- life cycle ---------------------------------------------------------------
    def initialize(self, start_time: float = 0.0) -> None:
        self.stepped = False
        self.setup(start_time)
        self.initialized = True
        self._stale = self.interface.feedthrough

    def step(self, t: float, h: float) -> None:
        if not self.initialized:
            raise CallingSequenceError(f"{self.interface.model_name}: do_step before initialisation")
        self.do_step(t, h)
        self.check_outputs(t + h)
        self._stale = False     # do_step leaves the outputs consistent with the present inputs
        self.stepped = True

    def check_outputs(self, t: float) -> None:
        """A step ends with finite Real outputs, or fails naming the first that is not (a host reads them
        as given: a NaN passed on is a wrong result with no one told)."""
        for v in self.interface.variables:
            if v.causality == "output" and v.type == "Real" and not math.isfinite(x := self.values[v.name]):
                raise NumericalError(f"{self.interface.model_name}: output {v.name} is {float(x)} at t = {t}")

    # -- to implement -------------------------------------------------------------
    def setup(self, start_time: float) -> None:
        """Validate parameters, build the model, and publish outputs at start_time."""
        raise NotImplementedError

    def do_step(self, t: float, h: float) -> None:
        raise NotImplementedError

    def evaluate(self) -> None:
        """Feedthrough blocks: recompute the outputs from the present inputs and state."""

    # -- state (roll-back) ----------------------------------------------------------
    def get_state(self) -> dict:
        """Everything needed to resume: values and hidden state (deep copy)."""
        return copy.deepcopy({"values": self.values, "hidden": self.hidden_state(),
                              "initialized": self.initialized, "stepped": self.stepped})

    def set_state(self, state: dict) -> None:
        state = copy.deepcopy(state)
        self.values = state["values"]
        self.initialized = state["initialized"]
        self.stepped = state["stepped"]
        self.restore_hidden_state(state["hidden"])
        # the state may have been taken between a set and a get: recompute the outputs on the next get
        self._stale = self.initialized and self.interface.feedthrough

    def hidden_state(self) -> Any:
        return None

    def restore_hidden_state(self, hidden: Any) -> None:
        pass
