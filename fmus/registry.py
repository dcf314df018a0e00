"""Every FMU the project builds, and how: the registry.

An entry names the component's block class ("module:Class", inside `components`, which the python
flavour bundles under a private name, so written relative to that package's root), the keyword
arguments the FMU builds it with, and for the native flavour its C model: the file
components/native/models/<model>.c with its header, the macros that select it within that file,
and the kernels (components/native/*.c, components/native/models/*_law.c, trajectory.c) and
shared C files it links besides those every model links (fmus/native_build.py COMMON). Adding an
FMU is one `register` call.

Models whose interface depends on the number of quadrotors (QUADROTOR_MODELS) exist per number:
`model_name("Plant", 6)` is "Plant_n6", registered on first use with n = 6 (a structural choice
made at build time: the C layout has QL_N = 6), while 4 keeps the plain name.
"""
from __future__ import annotations

import importlib
import re
import types
from dataclasses import dataclass, field, replace

QUADROTORS = range(3, 9)       # the numbers of quadrotors a scenario may ask for
DEFAULT_QUADROTORS = 4


@dataclass(frozen=True)
class NativeModel:
    model: str
    defines: tuple[str, ...] = ()
    links: tuple[str, ...] = ()


@dataclass(frozen=True)
class Entry:
    block: str
    kwargs: dict = field(default_factory=dict)
    native: NativeModel | None = None


_BASE: dict[str, Entry] = {}
_SIZED: dict[str, Entry] = {}
FMUS = types.MappingProxyType(_BASE)       # the registered FMUs (4 quadrotors), in registration order
SHARED = ("models/linalg.c", "models/plant_params.c")


def register(name: str, block: str, kwargs: dict | None = None, native: NativeModel | None = None) -> Entry:
    """Add the FMU `name` (a model identifier: letters, digits, underscores)."""
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise ValueError(f"FMU name {name!r}: letters, digits and underscores, starting with a letter")
    if name in _BASE:
        raise ValueError(f"FMU {name!r} is registered already")
    _BASE[name] = Entry(block, dict(kwargs or {}), native)
    return _BASE[name]


def unregister(name: str) -> None:
    """Remove an FMU that `register` added (tests register blocks of their own)."""
    del _BASE[name]


register("ToyIntegrator", "components.toys:Integrator", native=NativeModel("toys", ("TOY_INTEGRATOR",)))
register("ToyGain", "components.toys:Gain", native=NativeModel("toys", ("TOY_GAIN",)))
register("ToyFaulty", "components.toys:Faulty", native=NativeModel("toys", ("TOY_FAULTY",)))
register("Plant", "components.plant.block:ElasticPlant", {"n": 4}, NativeModel("plant", (), ("plant.c", *SHARED)))
register("PlantReduced", "components.plant.block:ReducedPlant", {"n": 4}, NativeModel("plant_reduced", (), SHARED))
register("Reference", "components.control.reference:Reference",
         native=NativeModel("reference", (), ("models/trajectory.c", *SHARED)))
register("LoadController", "components.control.load_block:LoadController", {"n": 4},
         NativeModel("load_controller", (), ("models/load_law.c", *SHARED)))
register("AttitudeController", "components.control.attitude:AttitudeController",
         native=NativeModel("attitude_controller", (), ("models/attitude_law.c", *SHARED)))
register("Disturbance", "components.control.disturbance:Disturbance",
         native=NativeModel("disturbance", (), ("models/table.c",)))

QUADROTOR_MODELS = ("Plant", "PlantReduced", "LoadController")
_SIZED_NAME = re.compile(r"^(?P<base>[A-Za-z][A-Za-z0-9]*)_n(?P<n>[0-9]+)$")


def model_name(base: str, n: int) -> str:
    """The model identifier of `base` for n quadrotors (the base name itself for 4 or for a model
    that does not depend on n); registers it on first use."""
    if base not in QUADROTOR_MODELS or n == DEFAULT_QUADROTORS:
        return base
    if n not in QUADROTORS:
        raise ValueError(f"quadrotors: {n} is not allowed; from {QUADROTORS.start} to {QUADROTORS.stop - 1}")
    name = f"{base}_n{n}"
    if name not in _SIZED:
        _SIZED[name] = replace(_BASE[base], kwargs={**_BASE[base].kwargs, "n": n})
    return name


def entry(name: str) -> Entry:
    """The entry of a registered FMU, or of a per-quadrotor-number one ("Plant_n6")."""
    if name in _BASE:
        return _BASE[name]
    m = _SIZED_NAME.match(name)
    if m and m["base"] in QUADROTOR_MODELS and int(m["n"]) in QUADROTORS and int(m["n"]) != DEFAULT_QUADROTORS:
        return _SIZED[model_name(m["base"], int(m["n"]))]
    raise KeyError(f"no FMU named {name!r}; registered: {', '.join(_BASE)} (and <model>_n3 .. _n8 of "
                   f"{', '.join(QUADROTOR_MODELS)})")


def known(name: str) -> bool:
    try:
        entry(name)
    except KeyError:
        return False
    return True


def factory(name: str):
    """The block class of an FMU, imported from this source tree."""
    module, cls = entry(name).block.split(":")
    return getattr(importlib.import_module(module), cls)


def make_block(name: str):
    """A fresh block configured as the FMU `name` builds it (named `name`)."""
    block = factory(name)(**entry(name).kwargs)
    if block.interface.model_name != name:
        block.interface = replace(block.interface, model_name=name)
    return block
