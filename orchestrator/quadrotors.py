"""The number of quadrotors of a scenario (`quadrotors = N`, top level, default 4) and what it decides.

- The models whose interface depends on N (fmus.registry.QUADROTOR_MODELS: Plant, PlantReduced,
  LoadController) run as their model for N (fmus.registry.model_name: "Plant" with N = 6 is
  "Plant_n6"). A scenario names the model itself; N says which one.
- An instance declared with `per_quadrotor = true` stands for N instances NAME1 .. NAMEN, the j-th
  with `index = j`, so that the naming rule connects each to quadrotor j (docs/orchestrator.md);
  all of them take the declaration's settings.
The orchestrator knows quadrotors only here, and only as names and counts.
"""
from __future__ import annotations

import re

from fmus.registry import DEFAULT_QUADROTORS, QUADROTOR_MODELS, QUADROTORS, model_name

KEY = "quadrotors"
PER_QUADROTOR = "per_quadrotor"
ALLOWED = f"a whole number from {QUADROTORS.start} to {QUADROTORS.stop - 1}"
_SIZED = re.compile(r"(?P<base>[A-Za-z][A-Za-z0-9]*)_n(?P<n>[0-9]+)\Z")


def count(top) -> int:
    """N from the scenario's top-level table (a scenario._Table); the error names the key and the range."""
    value = top.data.get(KEY, DEFAULT_QUADROTORS)
    if isinstance(value, bool) or not isinstance(value, int) or value not in QUADROTORS:
        raise top.error(KEY, f"must be {ALLOWED} (default {DEFAULT_QUADROTORS}), got {value!r}")
    return value


def expand(instances, n: int) -> dict[str, list[str]]:
    """Replace each per-quadrotor declaration of the [instances] table (a scenario._Table) by its n
    copies, in place and in declaration order; declaration name -> names of its copies."""
    groups: dict[str, list[str]] = {}
    out: dict = {}
    for name, spec in instances.data.items():
        if not isinstance(spec, dict) or PER_QUADROTOR not in spec:
            out[name] = spec
            continue
        flag = spec[PER_QUADROTOR]
        if not isinstance(flag, bool):
            raise instances.error(name, PER_QUADROTOR, f"must be true or false, got {flag!r}")
        if not flag:
            out[name] = {k: v for k, v in spec.items() if k != PER_QUADROTOR}
            continue
        if "index" in spec:
            raise instances.error(name, "index", f"is given by {PER_QUADROTOR} = true: copy j has index = j")
        groups[name] = [f"{name}{j}" for j in range(1, n + 1)]
        for j, copy in enumerate(groups[name], 1):
            out[copy] = {**{k: v for k, v in spec.items() if k != PER_QUADROTOR}, "index": j}
    for name, copies in groups.items():
        clash = next((c for c in copies if c in instances.data), None)
        if clash is not None:
            raise instances.error(name, f"{PER_QUADROTOR} = true names its copies {copies[0]} .. {copies[-1]}, "
                                        f"but [instances.{clash}] is declared too: rename one of them")
    instances.data.clear()
    instances.data.update(out)
    return groups


def model_for(model: str, n: int) -> str:
    """The model an instance of `model` runs with n quadrotors; ValueError for a per-N model name
    written into a scenario for another N."""
    m = _SIZED.match(model)
    if m and m["base"] in QUADROTOR_MODELS:
        if int(m["n"]) != n:
            raise ValueError(f"'{model}' is {m['base']} for {m['n']} quadrotors, but the scenario has "
                             f"{KEY} = {n}: write model = \"{m['base']}\" and set {KEY}")
        return model_name(m["base"], n)
    return model_name(model, n) if model in QUADROTOR_MODELS else model
