"""Every FMU the project builds: model identifier -> (block class as "module:Class", kwargs), and
for the native flavour its C model.

Adding an FMU is one line in each table. The module path is inside `components`, which the python
flavour bundles under a private name, so it is written relative to that package's root.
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



# model identifier -> its C model (components/native/models/<model>.c and .h), the macros that
# select it within that file, and the kernels (components/native/*.c) and shared C files it links
# besides those every model links (fmus/native_build.py COMMON)
NATIVE: dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]] = {
    "ToyIntegrator": ("toys", ("TOY_INTEGRATOR",), ()),
    "ToyGain": ("toys", ("TOY_GAIN",), ()),
    "ToyFaulty": ("toys", ("TOY_FAULTY",), ()),
    "Plant": ("plant", (), ("plant.c", "models/linalg.c", "models/plant_params.c")),
    "PlantReduced": ("plant_reduced", (), ("models/linalg.c", "models/plant_params.c")),
    "Reference": ("reference", (), ("reference.c", "models/linalg.c", "models/plant_params.c")),
    "LoadController": ("load_controller", (), ("load.c", "models/linalg.c", "models/plant_params.c")),
    "AttitudeController": ("attitude_controller", (), ("attitude.c", "models/linalg.c", "models/plant_params.c")),
    "Disturbance": ("disturbance", (), ()),
}


def factory(name: str):
    """The block class of a registered FMU, imported from this source tree."""
    module, cls = FMUS[name][0].split(":")
    return getattr(importlib.import_module(module), cls)


def make_block(name: str):
    """A fresh block configured as the FMU `name` builds it."""
    return factory(name)(**FMUS[name][1])
