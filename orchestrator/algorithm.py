"""The master algorithm: initialisation in dependency order, then fixed base steps in integer time.

Every instance steps with its own communication step, n_i base steps, starting at the base steps
m with m % n_i == 0, as t = m * base (in ticks, see timebase.py). Its outputs are read right after
its step and labelled with the step's end.

When a target instance T (step n_T) steps at m, an input fed by source S (step n_S) gets what the
scenario's coupling scheme gives (orchestrator/coupling/: gauss-seidel, S's latest outputs at that
moment; jacobi, libcosim's rule, the values of before m), and with
  extrapolation "linear": inputs of real type from a slower S are the straight line through the
                last two outputs T has received from S, evaluated at m; "hold": the last value.
Recorded values at t: each instance's outputs at its latest communication point <= t, and the
inputs it was last given (held over its step, as FMI holds them).
Warnings the instances report (fmi2Warning log messages, or a block's warn()) are taken after
initialisation and after every step and passed to `on_warning` as they come, as "instance 'NAME':
text" (orchestrator/warning_log.py keeps them).
run() hands the base steps to the C loop of stepper.py when it can take the runs (FMU instances,
Real values, no manipulator): the same algorithm, the same bytes; this module's step() is the
reference it is tested against.
"""
from __future__ import annotations

import math
import time as clock

from . import stepper
from .coupling import SCHEMES
from .errors import SimulationError
from .picking import finite_check, picker
from .structure import SystemStructure
from .timebase import to_seconds


COMPILED = True  # the default of Master(compiled=...)


class _Run:
    """One instance during execution: what is read, what is written, and the latest values."""

    def __init__(self, inst, slave, n: int, outputs: list[str], inputs: list[str]):
        self.name, self.slave, self.n = inst.name, slave, n
        self.out_names, self.in_names = outputs, inputs
        self.read, _ = slave.accessor(outputs)
        _, self.write = slave.accessor(inputs)
        start = {v.name: v.start for v in inst.model.variables}
        self.base = [inst.values.get(x, start[x]) for x in inputs]  # before manipulators
        self.inputs = list(self.base)
        self.outputs, self.outputs_at = [None] * len(outputs), None
        self.before, self.before_at = self.outputs, None
        self.feeds: list[_Feed] = []
        self.adjust = []
        self.steps, self.wall = 0, 0.0
        self.guarded, self.feeding = [], {}  # connected Real outputs: slot -> "target.input, ..."
        self._bad_output = None

    def plan_gather(self) -> None:
        """Where each input slot is found in [base..., feed 1's values..., feed 2's values, ...]."""
        where, offset = list(range(len(self.in_names))), len(self.in_names)
        for feed in self.feeds:
            for k, slot in enumerate(feed.slots):
                where[slot] = offset + k
            offset += len(feed.slots)
        self.gather = picker(where)

    def guard(self) -> None:
        """Set up the check of the connected Real outputs (after `guarded` is filled)."""
        self._bad_output = finite_check(self.guarded) if self.guarded else None

    def publish(self, m: int) -> None:
        values = self.read()
        # a NaN or Inf never crosses a connection
        k = self._bad_output(values) if self._bad_output is not None else None
        if k is not None:
            raise self.not_finite(k, values[k])
        self.before, self.before_at = self.outputs, self.outputs_at
        self.outputs, self.outputs_at = values, m

    def not_finite(self, slot: int, value) -> SimulationError:
        return SimulationError(self.name, f"output {self.out_names[slot]} is {value!r}", f"it feeds {self.feeding[slot]}")


class _Feed:
    """The connections from one source instance into one target: slot pairs and what was received."""

    def __init__(self, source: _Run, pairs, period: int, extrapolate: list[bool]):
        self.source, self.pairs, self.period = source, pairs, period
        self.slots = [i for _, i in pairs]        # the target's input slots, in the order of `cur`
        self._pick = picker([o for o, _ in pairs])
        self.extrapolate = extrapolate if any(extrapolate) else None
        self.cur, self.cur_at, self.prev, self.prev_at = None, None, None, None

    def take(self) -> None:
        src = self.source
        if src.outputs_at != self.cur_at or self.cur is None:
            self.prev, self.prev_at = self.cur, self.cur_at
            self.cur, self.cur_at = self._pick(src.outputs), src.outputs_at

    def values(self, m: int):
        """What the target's slots get at base step m: the last received, or its extrapolation."""
        if self.extrapolate is None or self.prev is None:
            return self.cur
        ratio = (m - self.cur_at) / (self.cur_at - self.prev_at)
        return [x + (x - x0) * ratio if lin else x for x, x0, lin in zip(self.cur, self.prev, self.extrapolate)]


class Master:
    def __init__(self, structure: SystemStructure, slaves: dict, observers=(), manipulators=(), on_warning=None,
                 compiled: bool | None = None):
        """compiled: step in C (stepper.py) where it can; False: always in Python; None: COMPILED."""
        sc = structure.scenario
        self.compiled = COMPILED if compiled is None else compiled
        self._stepper = None
        self.on_warning = on_warning
        self.structure, self.observers = structure, list(observers)
        self.base, self.start = sc.base_step, sc.start
        self.total = (sc.stop - sc.start) // sc.base_step  # base steps in the run
        self.record_every = sc.record_interval // sc.base_step
        self.coupling = SCHEMES[sc.coupling]
        self.m = 0  # base steps done
        self.runs = self._runs(structure, slaves, manipulators)
        self.order = [self.runs[n] for n in structure.order]
        self._columns(structure)

    # -- set-up: names to slots ----------------------------------------------------------------
    def _runs(self, st: SystemStructure, slaves, manipulators) -> dict[str, _Run]:
        record = {}
        for inst, var in st.record:
            record.setdefault(inst, []).append(var)
        runs = {}
        for inst in st.instances:
            model = inst.model
            used = {c.output for c in st.connections if c.source == inst.name}
            fed = {c.input for c in st.connections if c.target == inst.name}
            fed |= {x for m in manipulators for x in m.inputs(inst.name)}
            mine = record.get(inst.name, [])
            outputs = [v for v in model.names("output") if v in used or v in mine]
            inputs = [v for v in model.names("input") if v in fed or v in mine]
            run = _Run(inst, slaves[inst.name], inst.step // self.base, outputs, inputs)
            run.h = to_seconds(run.n * self.base)
            run.adjust = [a for a in (m.for_instance(inst.name, inputs) for m in manipulators) if a]
            for k, v in enumerate(outputs):
                targets = [f"{c.target}.{c.input}" for c in st.connections if c.source == inst.name and c.output == v]
                if targets and model[v].type == "Real":
                    run.guarded.append(k)
                    run.feeding[k] = ", ".join(targets)
            run.guard()
            runs[inst.name] = run
        extrapolate = st.scenario.extrapolation == "linear"
        for target in runs.values():
            by_source: dict[str, list] = {}
            for c in st.connections:
                if c.target == target.name:
                    by_source.setdefault(c.source, []).append(c)
            for name, conns in by_source.items():
                src = runs[name]
                pairs = [(src.out_names.index(c.output), target.in_names.index(c.input)) for c in conns]
                slower = extrapolate and src.n > target.n
                lin = [slower and st.instance(name).model[c.output].type == "Real" for c in conns]
                target.feeds.append(_Feed(src, pairs, math.lcm(src.n, target.n), lin))
            target.plan_gather()
        return runs

    def _columns(self, st: SystemStructure) -> None:
        self.columns, self.types, cells_at = [], [], []
        for inst, var in st.record:
            run = self.runs[inst]
            kind = st.instance(inst).model[var].causality
            self.types.append(st.instance(inst).model[var].type)
            slot = (run.out_names if kind == "output" else run.in_names).index(var)
            self.columns.append(f"{inst}.{var}")
            cells_at.append((run, kind == "output", slot))
        self.cells = cells_at  # column k: (run, from its outputs?, slot)
        # a row is one pick per (instance, outputs or inputs), then one reordering into column order
        groups: dict[tuple, list] = {}
        for col, (run, out, slot) in enumerate(cells_at):
            groups.setdefault((run.name, out), []).append((col, slot))
        order, self._row_groups = [], []
        for (name, out), cells in groups.items():
            self._row_groups.append((self.runs[name], out, picker([slot for _, slot in cells])))
            order += [col for col, _ in cells]
        where = [0] * len(order)
        for k, col in enumerate(order):
            where[col] = k
        self._row_order = picker(where)

    # -- execution ------------------------------------------------------------------------------
    def seconds(self, m: int) -> float:
        return to_seconds(self.start + m * self.base)

    def _inputs(self, run: _Run, m: int, initial: bool = False) -> list:
        if initial:  # from sources already initialised; the others leave the start value
            for feed in run.feeds:
                if feed.source.outputs_at is not None:
                    for o, i in feed.pairs:
                        run.base[i] = feed.source.outputs[o]
            values = list(run.base)
        else:
            # the inputs are one gather from [start values, feed 1's values, feed 2's, ...]
            values = list(run.base)
            for feed in run.feeds:
                if self.coupling.transfers(feed, m):
                    feed.take()
                values += feed.values(m)
            values = list(run.gather(values))
        for adjust in run.adjust:
            adjust(self.start + m * self.base, values)
        return values

    def _call(self, m: int, fn, *args) -> None:
        try:
            fn(*args)
        except SimulationError as e:
            raise e.at(self.seconds(m)) from None

    def initialize(self) -> None:
        """Start values, then each instance's initialisation after the sources it depends on."""
        t0 = self.seconds(0)
        for inst in self.structure.instances:
            run = self.runs[inst.name]
            names = list(inst.values)
            self._call(0, run.slave.accessor(names)[1], [inst.values[n] for n in names])
            self._call(0, run.slave.setup, t0)
            self._call(0, run.slave.enter_initialization)
        for run in self.order:
            run.inputs = self._inputs(run, 0, initial=True)
            self._call(0, run.write, run.inputs)
            self._call(0, run.slave.exit_initialization)
            self.collect_warnings(run)
            self._call(0, run.publish, 0)
        for run in self.order:  # the initial outputs are the first samples a connection receives
            for feed in run.feeds:
                feed.take()
        for obs in self.observers:
            obs.start(self.columns, self.types, t0, self.seconds(self.total))
        self._record(0)

    def _advance(self, run: _Run, m: int, t: float, values: list) -> None:
        """Step `run` from base step m (t seconds) on `values`."""
        run.inputs = values
        try:  # one handler for the step's calls (the hot loop): errors are stamped with the step's start
            run.write(values)
            began = clock.perf_counter()
            run.slave.step(t, run.h)
            run.wall += clock.perf_counter() - began
        except SimulationError as e:
            raise e.at(t) from None
        run.steps += 1
        self.collect_warnings(run)
        self._call(m + run.n, run.publish, m + run.n)  # outputs at the step's end

    def step(self) -> None:
        """One base step: every instance due at m steps, then a record if one is due."""
        m = self.m
        t = self.seconds(m)
        due = [r for r in self.order if m % r.n == 0]
        self.coupling.step(self, due, m, t)
        self.m = m + 1
        if self.m % self.record_every == 0 or self.m == self.total:
            self._record(self.m)

    def run(self, stop=None) -> None:
        """Step to the end, or, given `stop`, until stop() is true between two base steps."""
        if self.compiled and self._stepper is None and stepper.takes(self):
            self._stepper = stepper.Stepper(self)
        if self._stepper is not None:
            self._stepper.run(stop)
        elif stop is None:
            while self.m < self.total:
                self.step()
        else:
            while self.m < self.total and not stop():
                self.step()

    def terminate(self) -> None:
        """fmi2Terminate every instance, at the end of a completed run."""
        for run in self.order:
            self._call(self.m, run.slave.terminate)

    def collect_warnings(self, *runs: _Run) -> None:
        """Take what the instances (default: all) warned of, and hand it to on_warning."""
        for run in runs or self.runs.values():
            for text in run.slave.warnings():
                if self.on_warning is not None:
                    self.on_warning(f"instance '{run.name}': {text}")

    def _record(self, m: int) -> None:
        picked = []
        for run, out, pick in self._row_groups:
            picked += pick(run.inputs if not out else run.outputs if run.outputs_at <= m else run.before)
        self.sample(m, list(self._row_order(picked)))

    def sample(self, m: int, row: list) -> None:
        """Hand the record row of base step m to the observers."""
        t = self.seconds(m)
        for obs in self.observers:
            obs.sample(t, row)
