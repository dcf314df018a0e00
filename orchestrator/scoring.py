"""Scores of recorded error signals: MSE, largest and final magnitude, and the bound after a transient.

The MSE is the mean of the squared samples over the whole run, t0 and the end included: the
mean over a run's samples, which is how the paper reports its per-axis MSE. Declared in a
scenario's [metrics] table, or, without one, by the models: the outputs each declares tracking
errors (its Interface's `tracking`, an FMU's VendorAnnotations), those of them the run records.
The orchestrator knows only that these are numbers to score.
"""
from __future__ import annotations

import math

from .errors import ScenarioError
from .observers import Observer


def declared_metrics(structure) -> dict:
    """A [metrics] table of the recorded outputs the models declare tracking errors ({} if none is recorded)."""
    recorded = set(structure.record)
    signals = [f"{inst.name}.{v}" for inst in structure.instances for v in inst.model.tracking
               if (inst.name, v) in recorded]
    if not signals:
        return {}
    return {"signals": signals, "labels": signals, "reference_mse": None, "reference": "", "transient": None}


class ErrorScores(Observer):
    def __init__(self, spec: dict, where: str):
        self.spec, self.where = spec, where
        self.ready = False

    def start(self, columns, types, start_time, stop_time):
        missing = [s for s in self.spec["signals"] if s not in columns]
        if missing:
            raise ScenarioError(self.where, "metrics.signals", f"{', '.join(missing)} not recorded: add them to "
                                "[record] variables")
        self.index = [columns.index(s) for s in self.spec["signals"]]
        k = len(self.index)
        self.n, self.sq, self.peak, self.last = 0, [0.0] * k, [0.0] * k, [math.nan] * k
        self.n_after, self.peak_after, self.sq_after = 0, [0.0] * k, [0.0] * k
        self.ready = True

    def sample(self, time, row):
        late = self.spec["transient"] is not None and time >= self.spec["transient"] - 1e-12
        self.n += 1
        self.n_after += late
        for a, k in enumerate(self.index):
            x = float(row[k])
            self.sq[a] += x * x
            self.peak[a] = max(self.peak[a], abs(x))
            self.last[a] = x
            if late:
                self.sq_after[a] += x * x
                self.peak_after[a] = max(self.peak_after[a], abs(x))

    def result(self) -> dict:
        if not self.ready or self.n == 0:
            return {}
        rows = []
        ref = self.spec["reference_mse"]
        for a, label in enumerate(self.spec["labels"]):
            r = {"signal": self.spec["signals"][a], "label": label, "mse": self.sq[a] / self.n,
                 "max_abs": self.peak[a], "final": self.last[a]}
            if ref is not None:
                r["reference_mse"] = ref[a]
                r["ratio"] = r["mse"] / ref[a] if ref[a] else math.inf
            if self.n_after:
                r["after_transient"] = {"from": self.spec["transient"], "max_abs": self.peak_after[a],
                                        "rms": math.sqrt(self.sq_after[a] / self.n_after)}
            rows.append(r)
        return {"samples": self.n, "reference": self.spec["reference"], "signals": rows}


def table(scores: dict) -> str:
    """Plain-text table of the scores, for the terminal."""
    if not scores:
        return ""
    has_ref = any("reference_mse" in r for r in scores["signals"])
    w = max(8, *(len(r["label"]) for r in scores["signals"]))
    head = f"{'signal':<{w}} {'MSE':>10}" + (f" {'reference':>10} {'ratio':>6}" if has_ref else "") + \
        f" {'max |e|':>9} {'final':>10}"
    lines = [head]
    for r in scores["signals"]:
        line = f"{r['label']:<{w}} {r['mse']:>10.4g}"
        if has_ref:
            line += f" {r['reference_mse']:>10.4g} {r['ratio']:>6.2f}"
        line += f" {r['max_abs']:>9.4g} {r['final']:>10.3g}"
        if "after_transient" in r:
            line += f"   after {r['after_transient']['from']} s: max {r['after_transient']['max_abs']:.4g}"
        lines.append(line)
    if scores.get("reference"):
        lines.append(f"reference: {scores['reference']}")
    return "\n".join(lines)
