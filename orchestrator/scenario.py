"""Scenario files (TOML) -> a checked, frozen Scenario. Only the form is checked here; names of
models and variables are checked against the models in structure.py, still naming file and key.

See docs/orchestrator.md for the schema; every key is listed in the TOP/INSTANCE/... tables below.
"""
from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from components.text_file import FileRefused, read_file

from . import patterns, quadrotors, timebase
from .coupling import SCHEMES
from .errors import ScenarioError
from .naming import DEFAULT_INDEXED_NAMES

COUPLINGS = tuple(SCHEMES)
EXTRAPOLATIONS = ("hold", "linear")
IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")
FILE_VARIABLE = re.compile(r"(\A|[._])file\Z")  # its string value is a path (see _file_value)
MAX_FILE_BYTES = 16 * 2**20  # a scenario or sweep file; the shipped ones are a few kB
MAX_NESTING = 32  # arrays and tables within each other; a scenario needs 5, a sweep a few more

TOP = {
    "description": "free text", "start_time": "seconds (default 0)", "stop_time": "seconds",
    "quadrotors": f"number of quadrotors, {quadrotors.ALLOWED} (default 4): the models for that many, and the "
                  "copies of each instance declared per_quadrotor",
    "step": "default communication step of every instance, seconds",
    "base_step": "seconds (default: the greatest common divisor of the instance steps)",
    "coupling": f"one of {COUPLINGS} (default gauss-seidel)",
    "extrapolation": f"one of {EXTRAPOLATIONS} (default hold)",
    "fmu_dir": "folder of <model>.fmu files, relative to the scenario (default ../build/fmus)",
    "fmus": "table model -> .fmu file", "auto_connect": "true/false (default true)",
    "indexed_names": "table local-name pattern -> global-name template", "instances": "table of instances",
    "connections": "table 'target.input' = 'source.output'", "overrides": "array of override tables",
    "record": "table with variables and interval",
    "metrics": "table of error signals to score (see METRICS)",
}
INSTANCE = {"model": "model identifier", "step": "seconds", "index": "integer >= 1 (indexed instance)",
            "per_quadrotor": "true: one instance per quadrotor, NAME1 .. NAMEN with index 1 .. N",
            "parameters": "table name -> value", "inputs": "table name -> start value"}
OVERRIDE = {"variable": "'instance.input' (patterns allowed)", "value": "number or boolean",
            "start_time": "seconds (default: start)", "stop_time": "seconds (default: never)"}
METRICS = {"signals": "list of recorded 'instance.variable' names (no patterns) whose error is scored",
           "labels": "list of names for the signals, as long as signals (default: the signals)",
           "reference_mse": "list of numbers to print beside the MSE, as long as signals (e.g. the paper's)",
           "reference": "free text: where reference_mse comes from",
           "transient": "seconds: also score the signals after this time (ultimate bound)"}
RECORD = {"variables": "list of 'instance.variable' patterns (default: every output)",
          "interval": "seconds (default: the base step)"}


@dataclass(frozen=True)
class Setting:
    """One value for an instance's variable(s): `name` may be a pattern; `table` is where it came from."""
    name: str
    value: object
    table: str  # "parameters", "inputs" or "--set"
    where: str
    key: str


@dataclass(frozen=True)
class InstanceSpec:
    name: str
    model: str
    step: int  # ticks
    index: int | None
    settings: tuple[Setting, ...]


@dataclass(frozen=True)
class ConnectionSpec:
    target: str  # 'instance.input' or pattern
    source: str  # 'instance.output' or template
    where: str
    key: str


@dataclass(frozen=True)
class OverrideSpec:
    variable: str
    value: object
    start: int  # ticks
    stop: int | None
    where: str
    key: str


@dataclass(frozen=True)
class Scenario:
    path: Path
    description: str
    quadrotors: int
    start: int  # ticks
    stop: int
    base_step: int
    coupling: str
    extrapolation: str
    fmu_files: dict[str, Path]  # explicit [fmus] entries
    fmu_dir: Path
    auto_connect: bool
    indexed_names: tuple[tuple[str, str], ...]
    instances: tuple[InstanceSpec, ...]
    connections: tuple[ConnectionSpec, ...]
    overrides: tuple[OverrideSpec, ...]
    record: tuple[str, ...] | None  # None: every output
    record_interval: int
    metrics: dict  # {} or signals/labels/reference_mse/reference/transient
    data: dict = field(compare=False, repr=False)  # the TOML after --set, for the run summary

    def instance(self, name: str) -> InstanceSpec:
        return next(i for i in self.instances if i.name == name)

    def where(self) -> str:
        return str(self.path)


# ---------------------------------------------------------------------------------------------
class _Table:
    """A TOML table being read: typed lookups, and an error naming file and key for anything wrong."""

    def __init__(self, data: dict, key: str, file: str, cli_keys: set[str], allowed: dict[str, str], raw: str = ""):
        self.data, self.key, self.file, self.cli_keys, self.allowed = data, key, file, cli_keys, allowed
        self.raw = raw or key  # unquoted dotted key, to compare with --set keys
        if not isinstance(data, dict):
            raise self.error(f"must be a table, got {data!r}")
        unknown = [k for k in data if k not in allowed]
        if unknown:
            close = difflib.get_close_matches(unknown[0], list(allowed), n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise self.error(unknown[0], f"unknown key{hint}; allowed here: {', '.join(allowed)}")

    def path(self, *parts: str) -> str:
        """The key as TOML spells it: parts that are not bare keys are quoted ("cable.k")."""
        shown = [p if BARE_KEY.match(p) else f'"{p}"' for p in parts]  # an empty key shows as ""
        return ".".join(([self.key] if self.key else []) + shown)

    def origin(self, *parts: str) -> str:
        full = ".".join(([self.raw] if self.raw else []) + [p for p in parts if p])
        return "--set" if any(full == k or full.startswith(k + ".") for k in self.cli_keys) else self.file

    def error(self, *parts_and_message: str) -> ScenarioError:
        *parts, message = parts_and_message
        return ScenarioError(self.origin(*parts), self.path(*parts), message)

    def table(self, name: str, allowed: dict[str, str] | None = None, shown: str | None = None) -> "_Table":
        """The sub-table `name`; its errors name it `shown` (default: `name`)."""
        value = self.data.get(name, {})
        if allowed is None:  # free keys
            if not isinstance(value, dict):
                raise self.error(name, f"must be a table, got {value!r}")
            allowed = {k: "" for k in value}
        raw = f"{self.raw}.{name}" if self.raw else name
        return _Table(value, self.path(shown or name), self.file, self.cli_keys, allowed, raw)

    def get(self, name: str, types: tuple, default=None, required: bool = False):
        if name not in self.data:
            if required:
                raise self.error(name, f"is required ({self.allowed.get(name, '')})")
            return default
        value = self.data[name]
        if isinstance(value, bool) and bool not in types or not isinstance(value, types):
            raise self.error(name, f"must be {self.allowed.get(name) or ' or '.join(t.__name__ for t in types)}, "
                                   f"got {value!r}")
        return value

    def choice(self, name: str, options: tuple[str, ...]) -> str:
        value = self.get(name, (str,), options[0])
        if value not in options:
            raise self.error(name, f"must be one of {', '.join(options)}; got {value!r}")
        return value

    def seconds(self, name: str, default=None, required: bool = False, positive: bool = True) -> int | None:
        given = self.data.get(name)
        if name in self.data and (isinstance(given, bool) or not isinstance(given, (int, float))):
            shown = ("true" if given else "false") if isinstance(given, bool) else repr(given)
            raise self.error(name, f"must be a number of seconds, got {shown}")
        value = self.get(name, (int, float), default, required)
        if value is None:
            return None
        try:
            ticks = timebase.to_ticks(value)
        except ValueError as e:
            raise self.error(name, str(e)) from None
        if ticks < 0 or positive and ticks == 0:
            raise self.error(name, f"must be {'> 0' if positive else '>= 0'} s, got {value!r}")
        return ticks


def parse_assignment(text: str) -> tuple[str, object]:
    """'a.b=V' -> ('a.b', V): V read as a TOML value (1e5, true, [1, 2]), else kept as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError("--set", text, "expected KEY=VALUE, e.g. stop_time=2 or plant.cable.k=1e5")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except ValueError:  # TOMLDecodeError, or an integer of more than 4300 digits
        return key, raw.strip()
    except RecursionError:
        raise ScenarioError("--set", text, _TOO_DEEP) from None
    if _too_deep(value) is not None:
        raise ScenarioError("--set", text, _TOO_DEEP)
    return key, value


def _apply_cli(data: dict, assignments, instance_settings: dict, keys: set, groups: dict) -> None:
    """Put scenario-key assignments ((key, value, text) each) into `data` and their keys into `keys`;
    instance ones (the first part names an instance) into `instance_settings`. `groups`: per-quadrotor
    declaration -> its copies, which a key naming the declaration sets."""
    instances = data.get("instances", {}) if isinstance(data.get("instances"), dict) else {}
    for key, value, text in assignments:
        for key in _for_each_instance(key, instances, groups, text):
            _assign(data, key, value, text, instances, instance_settings, keys)


def _for_each_instance(key: str, instances: dict, groups: dict, text: str) -> list[str]:
    """'att*.eps' and 'instances.att*.step': one key per instance whose name matches the pattern;
    'att.eps', for the per-quadrotor declaration att: one per copy."""
    parts = key.split(".")
    at = 1 if parts[0] == "instances" and len(parts) > 2 else 0
    if len(parts) < 2 or not (patterns.is_pattern(parts[at]) or parts[at] in groups):
        return [key]
    names = groups.get(parts[at]) or [n for n in instances if patterns.match(parts[at], n) is not None]
    if not names:
        raise ScenarioError("--set", text, f"'{parts[at]}' matches no instance; instances: {', '.join(instances)}")
    return [".".join(parts[:at] + [n] + parts[at + 1:]) for n in names]


def _assign(data: dict, key: str, value, text: str, instances: dict, instance_settings: dict, keys: set) -> None:
    head, _, rest = key.partition(".")
    if head in instances and rest:
        instance_settings.setdefault(head, []).append((rest, value, text))
        return
    _known_instance(key, text, instances)
    node = data
    parts = key.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ScenarioError("--set", key, f"'{p}' is not a table")
    node[parts[-1]] = value
    keys.add(key)


def _known_instance(key: str, text: str, instances: dict) -> None:
    """A --set key whose first part is neither an instance nor a scenario key, or that sets
    instances.NAME.KEY of an instance the scenario does not have (only `model` adds one): an error
    suggesting the closest instance name."""
    parts = key.split(".")
    if parts[0] == "instances" and len(parts) > 2 and parts[1] not in instances and parts[2] != "model":
        name = parts[1]
    elif len(parts) > 1 and parts[0] not in TOP and parts[0] not in instances:
        name = parts[0]
    else:
        return
    close = difflib.get_close_matches(name, list(instances), n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    raise ScenarioError("--set", text, f"no instance '{name}'{hint}; instances: {', '.join(instances) or 'none'}")


# ---------------------------------------------------------------------------------------------
def _expand(name: str, value) -> list[tuple[str, object]]:
    """Arrays spell vectors and matrices: 'x' = [a, b] -> x[1], x[2]; [[..], [..]] -> x[i,k]."""
    if not isinstance(value, list):
        return [(name, value)]
    if all(isinstance(row, list) for row in value) and value:
        return [(f"{name}[{i},{k}]", x) for i, row in enumerate(value, 1) for k, x in enumerate(row, 1)]
    return [(f"{name}[{i}]", x) for i, x in enumerate(value, 1)]


def _scalar_ok(value) -> bool:
    return isinstance(value, (bool, int, str)) or isinstance(value, float) and not math.isnan(value)


def _settings(t: _Table, table: str) -> list[Setting]:
    out = []
    for name, value in t.table(table).data.items():
        for n, x in _expand(name, value):
            if not _scalar_ok(x):
                raise t.error(table, name, f"must be a number, boolean, string or array of them, got {x!r}")
            where = t.origin(table, name)
            out.append(Setting(n, _file_value(where, t.file, n, x), table, where, t.path(table, name)))
    return out


def _file_value(where: str, file: str, name: str, value):
    """A string for a variable named 'file' or '....file' (e.g. 'table.file') is a path: relative to the scenario
    file when it is written there (on the command line, --set, to the working directory)."""
    if not (FILE_VARIABLE.search(name) and isinstance(value, str) and value) or where != file:
        return value
    path = Path(value)
    return value if path.is_absolute() else str((Path(file).parent / path).resolve())


def _instances(top: _Table, default_step: int | None, cli: dict, count: int, groups: dict) -> list[InstanceSpec]:
    table = top.table("instances")
    if not table.data:
        raise top.error("instances", "at least one instance is required, e.g. [instances.plant] model = \"Plant\"")
    declared = {copy: name for name, copies in groups.items() for copy in copies}
    out = []
    for name in table.data:
        shown = declared.get(name, name)   # a per-quadrotor copy's errors name its declaration
        if not IDENTIFIER.match(shown) or shown in TOP:
            raise table.error(shown, "instance names are identifiers (letters, digits, _) other than top-level keys")
        t = table.table(name, INSTANCE, shown)
        if quadrotors.PER_QUADROTOR in t.data:
            raise t.error(quadrotors.PER_QUADROTOR, "which instances exist is decided before any --set setting: "
                                                    "write it in the scenario file")
        try:
            model = quadrotors.model_for(t.get("model", (str,), required=True), count)
        except ValueError as e:
            raise t.error("model", str(e)) from None
        step = t.seconds("step", required=default_step is None) or default_step
        index = t.get("index", (int,))
        if index is not None and index < 1:
            raise t.error("index", f"must be an integer >= 1, got {index}")
        settings = _settings(t, "parameters") + _settings(t, "inputs")
        for rest, value, text in cli.pop(name, []):
            for n, x in _expand(rest, value):
                settings.append(Setting(n, x, "--set", "--set", text))
        out.append(InstanceSpec(name, model, step, index, tuple(settings)))
    return out


def _connections(top: _Table) -> list[ConnectionSpec]:
    t = top.table("connections")
    out = []
    for target, source in t.data.items():
        if not isinstance(source, str):
            raise t.error(target, f"must be a string 'instance.output', got {source!r}")
        for side, text in (("target", target), ("source", source)):
            if "." not in text:
                raise t.error(target, f"{side} '{text}' must be written 'instance.variable'")
        out.append(ConnectionSpec(target, source, t.origin(target), t.path(target)))
    return out


def _overrides(top: _Table, start: int) -> list[OverrideSpec]:
    items = top.get("overrides", (list,), [])
    out = []
    for k, item in enumerate(items):
        t = _Table(item, f"overrides[{k}]", top.file, top.cli_keys, OVERRIDE, raw=f"overrides.{k}")
        variable = t.get("variable", (str,), required=True)
        value = t.get("value", (int, float, bool), required=True)
        on = t.seconds("start_time", positive=False)
        off = t.seconds("stop_time", positive=False)
        out.append(OverrideSpec(variable, value, start if on is None else on, off, t.origin(), t.key))
    return out


def _metrics(top: _Table) -> dict:
    if "metrics" not in top.data:
        return {}
    t = top.table("metrics", METRICS)
    signals = t.get("signals", (list,), required=True)
    if not signals or not all(isinstance(x, str) and "*" not in x and "." in x for x in signals):
        raise t.error("signals", "must be a non-empty list of recorded names like 'ctrl.ctrl.e_x[1]'")
    out = {"signals": list(signals), "labels": list(t.get("labels", (list,), signals)),
           "reference_mse": t.get("reference_mse", (list,)), "reference": t.get("reference", (str,), ""),
           "transient": None}
    if len(out["labels"]) != len(signals):
        raise t.error("labels", f"must have {len(signals)} entries, one per signal")
    ref = out["reference_mse"]
    if ref is not None and (len(ref) != len(signals) or not all(isinstance(x, (int, float)) for x in ref)):
        raise t.error("reference_mse", f"must be {len(signals)} numbers, one per signal")
    if "transient" in t.data:
        out["transient"] = timebase.to_seconds(t.seconds("transient"))
    return out


def _gcd(values) -> int:
    return math.gcd(*values)


_TOO_DEEP = f"nested more than {MAX_NESTING} levels deep (arrays and tables within each other)"


def _too_deep(data) -> str | None:
    """Where the first value nested more than MAX_NESTING levels deep begins (its key to a few levels,
    then '...'), else None. Checked without recursion: the readers of a scenario recurse into its values."""
    todo = [(data, 0, "")]
    while todo:
        value, depth, key = todo.pop()
        if depth > MAX_NESTING:
            return key
        items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
        todo += [(v, depth + 1, _inner_key(key, k, isinstance(value, list), depth)) for k, v in items]
    return None


def _inner_key(key: str, part, index: bool, depth: int) -> str:
    if depth >= 4:
        return key if key.endswith("...") else key + "..."
    return f"{key}[{part}]" if index else f"{key}.{part}" if key else str(part)


def read_text_file(path: Path, what: str, cap: int = MAX_FILE_BYTES) -> str:
    """The text of a scenario or sweep file: a regular file of at most `cap` bytes in UTF-8, read as
    every untrusted file is (components/text_file.py: a FIFO, device or folder refused before it is
    read); ScenarioError naming the file otherwise."""
    file = str(path)
    try:
        data = read_file(file, cap, f"the limit of a {what} file")
    except FileRefused as e:
        raise ScenarioError(file, "", f"no such {what} file" if e.absent else f"cannot read: {e.reason}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(file, "", f"cannot read: not UTF-8 text ({e.reason} at byte {e.start})") from None


def read_toml(path: Path, what: str) -> dict:
    """A TOML file's table; ScenarioError naming the file when it is missing, unreadable, not TOML or
    nested too deeply (read_text_file says which files are read)."""
    text = read_text_file(path, what)
    try:
        data = tomllib.loads(text)
    except ValueError as e:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise ScenarioError(str(path), "", f"not valid TOML: {e}") from None
    except RecursionError:
        raise ScenarioError(str(path), "", f"not read: {_TOO_DEEP}") from None
    deep = _too_deep(data)
    if deep is not None:
        raise ScenarioError(str(path), deep, _TOO_DEEP)
    return data


def load_scenario(path: Path | str, assignments=(), fmu_dir: Path | None = None) -> Scenario:
    """Read and check a scenario; `assignments` are --set KEY=VALUE texts, `fmu_dir` replaces fmu_dir."""
    path = Path(path)
    file = str(path)
    data = read_toml(path, "scenario")
    parsed = [(*parse_assignment(text), text) for text in assignments]
    cli: dict = {}
    cli_keys: set[str] = set()
    # the number of quadrotors decides which instances exist, so it is set before any setting names one
    _apply_cli(data, [a for a in parsed if a[0] == quadrotors.KEY], cli, cli_keys, {})
    n = quadrotors.count(_Table(data, "", file, cli_keys, TOP))
    groups = quadrotors.expand(_Table(data, "", file, cli_keys, TOP).table("instances"), n)
    _apply_cli(data, [a for a in parsed if a[0] != quadrotors.KEY], cli, cli_keys, groups)
    top = _Table(data, "", file, cli_keys, TOP)

    start = top.seconds("start_time", 0, positive=False)
    stop = top.seconds("stop_time", required=True)
    if stop <= start:
        raise top.error("stop_time", f"must be after start_time ({timebase.to_seconds(start)} s)")
    instances = _instances(top, top.seconds("step"), cli, n, groups)
    steps = [i.step for i in instances]
    base = top.seconds("base_step") or _gcd(steps)
    for i in instances:
        if i.step % base:
            raise ScenarioError(file, f"instances.{i.name}.step", f"{timebase.to_seconds(i.step)} s is not a whole "
                                f"multiple of base_step = {timebase.to_seconds(base)} s")
        if (stop - start) % i.step:
            raise top.error("stop_time", f"the run ({timebase.to_seconds(stop - start)} s) must be a whole number "
                                         f"of steps of every instance; '{i.name}' steps {timebase.to_seconds(i.step)} s")
    record = top.table("record", RECORD)
    variables = record.get("variables", (list,))
    if variables is not None and not all(isinstance(v, str) for v in variables):
        raise record.error("variables", "must be a list of strings like 'plant.load.x[*]'")
    interval = record.seconds("interval") or base
    if interval % base:
        raise record.error("interval", f"must be a whole multiple of the base step ({timebase.to_seconds(base)} s)")

    metrics = _metrics(top)

    fmus = top.table("fmus")
    files = {}
    for model, f in fmus.data.items():
        if not isinstance(f, str):
            raise fmus.error(model, f"must be a path to an .fmu file, got {f!r}")
        files[model] = (path.parent / f).resolve() if fmus.origin(model) == file else Path(f).resolve()
    if fmu_dir is None:
        fmu_text = top.get("fmu_dir", (str,), "../build/fmus")
        fmu_dir = (path.parent / fmu_text) if top.origin("fmu_dir") == file else Path(fmu_text)

    indexed = top.table("indexed_names") if "indexed_names" in data else None
    names = DEFAULT_INDEXED_NAMES if indexed is None else tuple(indexed.data.items())
    for pattern, template in names:
        if not isinstance(template, str) or template.count("*") != pattern.count("*"):
            raise top.error("indexed_names", pattern, "must be a string with as many '*' as the pattern")

    return Scenario(
        path=path, description=top.get("description", (str,), ""), quadrotors=n, start=start, stop=stop, base_step=base,
        coupling=top.choice("coupling", tuple(SCHEMES)), extrapolation=top.choice("extrapolation", EXTRAPOLATIONS),
        fmu_files=files, fmu_dir=Path(fmu_dir).resolve(), auto_connect=top.get("auto_connect", (bool,), True),
        indexed_names=tuple(names), instances=tuple(instances), connections=tuple(_connections(top)),
        overrides=tuple(_overrides(top, start)), record=None if variables is None else tuple(variables),
        record_interval=interval, metrics=metrics, data=data)
