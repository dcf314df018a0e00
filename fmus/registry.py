"""Every FMU the project builds: model identifier -> (block class as "module:Class", kwargs).

Adding an FMU is one line here. The module path is inside `components`, which fmus/build.py
bundles under a private name, so it is written relative to that package's root.
"""
from __future__ import annotations

import importlib

FMUS: dict[str, tuple[str, dict]] = {
    "ToyIntegrator": ("components.toys:Integrator", {}),
    "ToyGain": ("components.toys:Gain", {}),
    "ToyFaulty": ("components.toys:Faulty", {}),
    "Plant": ("components.plant.block:ElasticPlant", {"n": 4}),
    "PlantReduced": ("components.plant.block:ReducedPlant", {"n": 4}),
    "Reference": ("components.control.reference:Reference", {}),
    "LoadController": ("components.control.load_block:LoadController", {"n": 4}),
    "AttitudeController": ("components.control.attitude:AttitudeController", {}),
    "Disturbance": ("components.control.disturbance:Disturbance", {}),
}


def factory(name: str):
    """The block class of a registered FMU, imported from this source tree."""
    module, cls = FMUS[name][0].split(":")
    return getattr(importlib.import_module(module), cls)


def make_block(name: str):
    """A fresh block configured as the FMU `name` builds it."""
    return factory(name)(**FMUS[name][1])
