"""Per-scenario copies of the FMUs: the scenario's parameter and input start values written in.

Each copy differs from the built FMU only in modelDescription.xml (the start values, and a GUID
derived from them: a GUID fingerprints the description, and libcosim caches unpacked FMUs by
GUID) and in resources/start_values.json, which the FMU applies on instantiation (fmus/adapter.py)
so that the values hold in hosts that set no start values at all (FMPy's SSP runner).
Instances of one model with the same values share one copy, named after the model; if their
values differ, each group gets its own copy, named after its first instance.
"""
from __future__ import annotations

import json
import uuid
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from fmus.archive import read_zip, write_zip
from fmus.description import COPY_GUID, START_VALUES, xml_value

from .xmltext import xml_bytes


@dataclass(frozen=True)
class Copy:
    file: str  # file name of the copy, e.g. "Plant.fmu" or "AttitudeController_att1.fmu"
    model: str
    values: dict  # variable -> typed start value
    instances: tuple[str, ...]


def plan(structure) -> dict[str, Copy]:
    """instance name -> the copy it runs on."""
    groups: dict[str, dict[str, list]] = {}  # model -> canonical values -> instances
    for inst in structure.instances:
        key = json.dumps(inst.values, sort_keys=True)
        groups.setdefault(inst.model.name, {}).setdefault(key, []).append(inst.name)
    out = {}
    for model, by_values in groups.items():
        for key, names in by_values.items():
            file = f"{model}.fmu" if len(by_values) == 1 else f"{model}_{names[0]}.fmu"
            copy = Copy(file, model, json.loads(key), tuple(names))
            out.update(dict.fromkeys(names, copy))
    return out


def _description(text: bytes, values: dict, types: dict) -> bytes:
    root = ElementTree.fromstring(text)
    found = set()
    for sv in root.iter("ScalarVariable"):
        name = sv.get("name")
        if name in values:
            next(iter(sv)).set("start", xml_value(types[name], values[name]))
            found.add(name)
    missing = set(values) - found
    if missing:
        raise ValueError(f"{root.get('modelName')}: no variables {sorted(missing)} in modelDescription.xml")
    if values:
        guid = uuid.uuid5(uuid.NAMESPACE_URL, f"{root.get('guid')}:{json.dumps(values, sort_keys=True)}")
        root.set("guid", f"{{{guid}}}")
    return xml_bytes(root, space="\t")


def write_copy(source: Path, dest: Path, copy: Copy, model) -> Path:
    """Write `copy` of the FMU file `source` (ModelInfo `model`) to `dest`, reproducibly."""
    types = {v.name: v.type for v in model.variables}
    entries = read_zip(source)
    entries["modelDescription.xml"] = _description(entries["modelDescription.xml"], copy.values, types)
    if copy.values:
        entries[f"resources/{START_VALUES}"] = (json.dumps(copy.values, indent=1, sort_keys=True) + "\n").encode()
        # a native binary accepts the GUID of its own build or the one its resources name
        guid = ElementTree.fromstring(entries["modelDescription.xml"]).get("guid")
        entries[f"resources/{COPY_GUID}"] = (guid + "\n").encode()
    return write_zip(dest, entries)
