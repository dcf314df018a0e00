"""The system structure: instances, their start values and the connections between them, by name.

Built from a Scenario and the ModelInfo of each model, and checked: unknown instance or variable,
wrong causality, type or unit, an input with no source and no start value, an input fed twice, an
ambiguous default connection, an algebraic loop among feedthrough instances. Nothing here runs a
model; the execution (algorithm.py) works on indices derived from this.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass

from . import patterns
from .errors import ScenarioError
from .graph import dependency_order
from .models import ModelInfo, coerce
from .naming import global_name
from .scenario import Scenario


@dataclass(frozen=True)
class Connection:
    source: str
    output: str
    target: str
    input: str
    origin: str  # the scenario key, or "default rule"


@dataclass(frozen=True)
class InstanceDef:
    name: str
    model: ModelInfo
    step: int  # ticks
    index: int | None
    values: dict  # parameter and input start values the scenario sets, typed


@dataclass(frozen=True)
class Override:
    instance: str
    input: str
    value: object
    start: int
    stop: int | None


@dataclass(frozen=True)
class SystemStructure:
    scenario: Scenario
    instances: tuple[InstanceDef, ...]  # declaration order
    connections: tuple[Connection, ...]
    order: tuple[str, ...]  # sources before the feedthrough instances they feed
    overrides: tuple[Override, ...]
    record: tuple[tuple[str, str], ...]  # (instance, variable)
    warnings: tuple[str, ...] = ()

    def instance(self, name: str) -> InstanceDef:
        return next(i for i in self.instances if i.name == name)


def _suggest(name: str, names) -> str:
    close = difflib.get_close_matches(name, list(names), n=3)
    return f" (did you mean {', '.join(close)}?)" if close else ""


def _split(text: str, instances: dict, where: str, key: str) -> tuple[str, str]:
    inst, _, var = text.partition(".")
    if inst not in instances:
        raise ScenarioError(where, key, f"unknown instance '{inst}' in '{text}'; instances: {', '.join(instances)}")
    return inst, var


def _resolve(inst: InstanceDef, name: str, causalities: tuple[str, ...], where: str, key: str) -> list[str]:
    """Variable names of `inst` that `name` (or pattern) denotes, all of the given causalities."""
    model, kinds = inst.model, " or ".join(causalities)
    allowed = model.names(*causalities)
    if patterns.is_pattern(name):
        found = patterns.select(name, allowed)
        if not found:
            raise ScenarioError(where, key, f"pattern '{name}' matches no {kinds} of {inst.name} ({model.name})")
        return found
    var = model.get(name)
    if var is None:
        raise ScenarioError(where, key, f"{model.name} has no variable '{name}'{_suggest(name, model.names(*causalities))}")
    if var.causality not in causalities:
        raise ScenarioError(where, key, f"'{name}' of {model.name} is {var.causality}, not {kinds}")
    return [name]


def _typed(inst: InstanceDef, name: str, value, where: str, key: str):
    try:
        return coerce(inst.model[name].type, value, f"{inst.name}.{name}")
    except ValueError as e:
        raise ScenarioError(where, key, str(e)) from None


def _instances(sc: Scenario, models: dict[str, ModelInfo]) -> dict[str, InstanceDef]:
    out = {}
    for spec in sc.instances:
        inst = InstanceDef(spec.name, models[spec.model], spec.step, spec.index, {})
        for s in spec.settings:  # in file order; a later setting wins
            kinds = {"parameters": ("parameter",), "inputs": ("input",)}.get(s.table, ("parameter", "input"))
            for name in _resolve(inst, s.name, kinds, s.where, s.key):
                inst.values[name] = _typed(inst, name, s.value, s.where, s.key)
        out[spec.name] = inst
    return out


def _check_pair(src: InstanceDef, out: str, dst: InstanceDef, inp: str, where: str, key: str):
    o, i = src.model.get(out), dst.model.get(inp)
    if o is None:
        raise ScenarioError(where, key, f"{src.model.name} has no variable '{out}'{_suggest(out, src.model.names('output'))}")
    if o.causality != "output":
        raise ScenarioError(where, key, f"'{out}' of {src.model.name} is {o.causality}, not output: a source must be an output")
    if src.name == dst.name:
        raise ScenarioError(where, key, f"'{src.name}.{out}' would feed its own instance")
    if o.type != i.type:
        raise ScenarioError(where, key, f"type mismatch: {src.name}.{out} is {o.type}, {dst.name}.{inp} is {i.type}")
    if o.unit and i.unit and o.unit != i.unit:  # the toys mix units freely, so a warning, not an error
        return f"{key}: unit mismatch: {src.name}.{out} is in {o.unit}, {dst.name}.{inp} in {i.unit}"
    return None


def _explicit(sc: Scenario, insts: dict[str, InstanceDef], warnings: list) -> dict[tuple[str, str], Connection]:
    made: dict[tuple[str, str], Connection] = {}
    for c in sc.connections:
        t_inst, t_var = _split(c.target, insts, c.where, c.key)
        s_inst, s_var = _split(c.source, insts, c.where, c.key)
        dst, src = insts[t_inst], insts[s_inst]
        for inp in _resolve(dst, t_var, ("input",), c.where, c.key):
            captures = patterns.match(t_var, inp)
            try:
                out = patterns.fill(s_var, captures)
            except ValueError as e:
                raise ScenarioError(c.where, c.key, str(e)) from None
            warnings.append(_check_pair(src, out, dst, inp, c.where, c.key))
            if (t_inst, inp) in made:
                raise ScenarioError(c.where, c.key, f"{t_inst}.{inp} is already fed by "
                                                    f"{made[(t_inst, inp)].origin}; an input has one source")
            made[(t_inst, inp)] = Connection(s_inst, out, t_inst, inp, c.key)
    return made


def _default_rule(sc: Scenario, insts: dict[str, InstanceDef], made: dict, warnings: list) -> None:
    outputs: dict[str, list[tuple[str, str]]] = {}
    for inst in insts.values():
        for name in inst.model.names("output"):
            outputs.setdefault(global_name(name, inst.index, sc.indexed_names), []).append((inst.name, name))
    for inst in insts.values():
        for inp in inst.model.names("input"):
            if (inst.name, inp) in made:
                continue
            g = global_name(inp, inst.index, sc.indexed_names)
            sources = [s for s in outputs.get(g, []) if s[0] != inst.name]
            if len(sources) > 1:
                raise ScenarioError(sc.where(), "connections", f"{inst.name}.{inp} (global name '{g}') matches "
                                    f"several outputs: {', '.join('.'.join(s) for s in sources)}; connect it explicitly")
            if sources:
                src, out = sources[0]
                warnings.append(_check_pair(insts[src], out, inst, inp, sc.where(), f"default rule for {inst.name}.{inp}"))
                made[(inst.name, inp)] = Connection(src, out, inst.name, inp, "default rule")


def _unfed(sc: Scenario, insts: dict[str, InstanceDef], made: dict) -> None:
    for inst in insts.values():
        missing = [n for n in inst.model.names("input") if (inst.name, n) not in made and n not in inst.values]
        if missing:
            shown = ", ".join(missing[:8]) + (f" and {len(missing) - 8} more" if len(missing) > 8 else "")
            example = f'"{missing[0]}" = {_toml(inst.model[missing[0]].start)}'
            raise ScenarioError(sc.where(), f"instances.{inst.name}",
                                f"inputs with no source and no start value: {shown}. Connect them, or give "
                                f"values in [instances.{inst.name}.inputs] (patterns allowed), e.g. {example}")


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return f'"{value}"' if isinstance(value, str) else repr(value)


def _order(sc: Scenario, insts: dict[str, InstanceDef], conns) -> list[str]:
    edges = [(c.source, c.target) for c in conns]
    order, cycle = dependency_order(list(insts), {n: i.model.feedthrough for n, i in insts.items()}, edges)
    if cycle:
        links = []
        for a, b in zip(cycle, cycle[1:]):
            c = next(c for c in conns if c.source == a and c.target == b)
            links.append(f"{a}.{c.output} -> {b}.{c.input}")
        raise ScenarioError(sc.where(), "connections", f"algebraic loop among feedthrough instances "
                            f"{' -> '.join(cycle)} ({'; '.join(links)}); a loop needs an instance without "
                            "direct feedthrough")
    return order


def _overrides(sc: Scenario, insts: dict[str, InstanceDef]) -> list[Override]:
    out = []
    for o in sc.overrides:
        name, var = _split(o.variable, insts, o.where, o.key)
        for inp in _resolve(insts[name], var, ("input",), o.where, o.key + ".variable"):
            value = _typed(insts[name], inp, o.value, o.where, o.key + ".value")
            out.append(Override(name, inp, value, o.start, o.stop))
    return out


def _record(sc: Scenario, insts: dict[str, InstanceDef]) -> list[tuple[str, str]]:
    candidates = [(i.name, v.name) for i in insts.values() for v in i.model.variables
                  if v.causality in ("output", "input") and v.type != "String"]
    if sc.record is None:
        return [(n, v) for n, v in candidates if insts[n].model[v].causality == "output"]
    chosen: dict[tuple[str, str], None] = {}
    for pattern in sc.record:
        found = [c for c in candidates if patterns.match(pattern, f"{c[0]}.{c[1]}") is not None]
        if not found:
            raise ScenarioError(sc.where(), "record.variables", f"'{pattern}' matches no recordable (non-String "
                                "input or output) variable; write 'instance.variable', '*' for any text")
        chosen.update(dict.fromkeys(found))
    return list(chosen)


def build_structure(sc: Scenario, models: dict[str, ModelInfo]) -> SystemStructure:
    insts, warnings = _instances(sc, models), []
    made = _explicit(sc, insts, warnings)
    if sc.auto_connect:
        _default_rule(sc, insts, made, warnings)
    _unfed(sc, insts, made)
    conns = tuple(made.values())
    return SystemStructure(sc, tuple(insts.values()), conns, tuple(_order(sc, insts, conns)),
                           tuple(_overrides(sc, insts)), tuple(_record(sc, insts)), tuple(filter(None, warnings)))
