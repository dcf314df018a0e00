"""A failed run explained: one first line for people, the technical record after it.

The record (RunResult.error, summary.json "error") keeps everything: the instance, the FMI call
and its status, the time, what the FMU logged, where the scenario set the parameter. The first
line (`headline`) says what is wrong in the scenario's own terms and nothing of FMI or Python:
    plant.m_L = nan (set by --set): must be a finite number
    ctrl.k_x = 0 (set by --set, over scenarios/paper_nominal.toml): gains must be finite and > 0
    instance 'plant' failed at t = 0.244 s: Plant: state became non-finite ...
A model's failure message has the form "<Model>.<call>(...) failed: <Kind>: <text>" (the native
FMUs' and the python flavour's), or "<Kind>: <text>" (a block in this process); a ParameterError's
text is "parameter '<name>': <message>". The parameter is found among the instance's variables
(`attach[j].r` stands for every attach[<j>].r) and in the scenario's settings of them.
"""
from __future__ import annotations

import re
import tomllib

from . import patterns
from .errors import SimulationError

# a model's "<Model>.<call>(...) failed: [<Kind>: ]<text>", else a block's "<Kind>: <text>"
_FAILED = (re.compile(r"(?:^|; )[A-Za-z]\w*\.[a-z_]+(?:\([^)]*\))? failed: (?:(?P<kind>[A-Z]\w*Error): )?"
                      r"(?P<text>.*)", re.S),
           re.compile(r"^(?P<kind>[A-Z]\w*Error): (?P<text>.*)", re.S))
_PARAMETER = re.compile(r"parameter '(?P<name>[^']+)': (?P<message>.*)", re.S)
_GOT = re.compile(r",? got [^,;]+$")
# pythonfmu adds this after the model's message; it says nothing the message does not
_PYTHON_TAIL = "; Fatal py exception encountered"
_PHASES = {"fmi2DoStep": "a step", "fmi2ExitInitializationMode": "initialisation",
           "fmi2EnterInitializationMode": "initialisation", "fmi2SetupExperiment": "initialisation",
           "fmi2Instantiate": "instantiation", "loading": "loading the FMU", "extracting": "extracting the FMU",
           "fmi2Terminate": "termination", "fmi2Set": "setting its values", "fmi2Get": "reading its values"}


def model_message(detail: str) -> tuple[str, str] | None:
    """(kind or None, text) of the model's own failure message within what an instance logged, if any."""
    m = _FAILED[0].search(detail) or _FAILED[1].match(detail)
    if not m:
        return None
    return m["kind"], m["text"].split(_PYTHON_TAIL)[0].strip()


def settings_of(structure, instance: str, parameter: str) -> tuple[list[str], list]:
    """The instance's variables a parameter name denotes, and the scenario's settings of them."""
    if instance not in structure.order:
        return [], []
    named = re.compile(re.escape(parameter).replace(r"\[j\]", r"\[\d+\]") + r"(\[[\d,]+\])?\Z")
    model = structure.instance(instance).model
    denoted = [v for v in model.names("parameter", "input") if named.match(v)]
    hits = [s for s in structure.scenario.instance(instance).settings
            if any(v == s.name or patterns.match(s.name, v) is not None for v in denoted)] if denoted else []
    return denoted, hits


def where_set(structure, error: SimulationError) -> str:
    """For the record: where the scenario set the parameter a failure is about (all of its settings)."""
    m = _PARAMETER.search(error.detail)
    if not m:
        return ""
    denoted, hits = settings_of(structure, error.instance, m["name"])
    if not denoted:
        return ""
    if not hits:
        return " [not set by the scenario: the model's default]"
    return " [set by " + "; ".join(dict.fromkeys(f"{s.where}: {s.key}" for s in hits)) + "]"


def headline(structure, error: SimulationError) -> str:
    """The first line: what is wrong, and where it was set."""
    said = model_message(error.detail)
    if said is not None:
        kind, text = said
        p = _PARAMETER.match(text) if kind == "ParameterError" else None
        if p:
            return _parameter_line(structure, error.instance, p["name"], p["message"])
        return f"instance '{error.instance}' failed{_at(error)}: {text}"
    if error.what.startswith(("fmi2", "loading", "extracting")):
        phase = next((v for k, v in _PHASES.items() if error.what.startswith(k)), "a call")
        return f"instance '{error.instance}' failed in {phase}{_at(error)}, giving no reason"
    return str(error)


def _at(error: SimulationError) -> str:
    return "" if error.time is None else f" at t = {error.time!r} s"


def _parameter_line(structure, instance: str, name: str, message: str) -> str:
    _, hits = settings_of(structure, instance, name)
    if not hits:
        return f"{instance}.{name} (the model's default): {message}"
    last = hits[-1]  # the setting in force: --set comes after the file
    same_key = [s for s in hits if s.key == last.key]
    if len(same_key) == 1 and not patterns.is_pattern(last.name):  # one element: as the user named it
        name = last.name
    shown = _value(structure, last, same_key)
    where = "set by --set" if last.where == "--set" else f"set in {last.where}: {last.key}"
    overridden = [s for s in hits if s.where != last.where]
    if overridden and last.where == "--set":
        where += f", over {overridden[-1].where}"
    return f"{instance}.{name} = {shown} ({where}): {_GOT.sub('', message)}"


def _value(structure, setting, same_key: list) -> str:
    """The value as the user wrote it: the text after '=' of --set, else the TOML value of the key."""
    if setting.where == "--set":
        return setting.key.partition("=")[2].strip()
    if len(same_key) == 1:
        return _toml(setting.value)
    node = structure.scenario.data
    try:
        path = tomllib.loads(f"{setting.key} = 0")
        while isinstance(path, dict):
            (key, path), = path.items()
            node = node[key]
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError):
        return _toml(setting.value)
    return _toml(node)


def _toml(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, str):
        return f'"{x}"'
    if isinstance(x, list):
        return "[" + ", ".join(_toml(v) for v in x) + "]"
    return repr(x)
