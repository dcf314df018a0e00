"""The `direct` backend: the components stepped in this process, without FMU files.

An instance runs the same C model its native FMU contains (the binary of the build cache,
fmus/native_build.py, called through the FMI layer in this process), so the direct and fmu backends
give the same bytes. An instance whose scenario sets `kernel = "numpy"`, or whose model has no C
model, runs the Python block instead (fmus.registry.make_block): the readable oracle the C is
tested against.
"""
from __future__ import annotations

import functools

from ..errors import ScenarioError, SimulationError
from ..models import CAST, ModelInfo, from_interface
from .fmi import FmuBackend

ORACLE = "numpy"


class DirectBackend:
    def __init__(self, scenario):
        self.scenario = scenario
        self._native: FmuBackend | None = None
        self._blocks: set[str] = set()   # models with an instance run as its Python block

    def model(self, name: str, key: str) -> ModelInfo:
        from fmus.registry import FMUS, entry, known
        if not known(name):
            raise ScenarioError(self.scenario.where(), key, f"unknown model '{name}'; registered: {', '.join(FMUS)}")
        return _model_info(name, repr(entry(name)))

    def instantiate(self, model: ModelInfo, name: str, values: dict | None = None):
        from fmus.registry import entry
        if (values or {}).get("kernel") == ORACLE or entry(model.name).native is None:
            self._blocks.add(model.name)
            return BlockSlave(model, name)
        if self._native is None:
            self._native = FmuBackend(self.scenario, resolve=_cached_fmu)
        self._native.model(model.name, model.name)
        return self._native.instantiate(model, name)

    def provenance(self) -> dict:
        """Per model: the cached native FMU its instances ran (file, GUID), and whether some ran as the Python block."""
        out = self._native.provenance() if self._native is not None else {}
        for name in sorted(self._blocks):
            out.setdefault(name, {})["python_block"] = True
        return dict(sorted(out.items()))

    def close(self) -> None:
        if self._native is not None:
            self._native.close()


@functools.lru_cache(maxsize=256)
def _model_info(name: str, registered_as: str) -> ModelInfo:
    """The model's variables from its interface, once per process per registry entry: building a
    block to read them costs ~17 ms for the Plant, and every run asks."""
    from fmus.registry import make_block
    return from_interface(make_block(name).interface)


def _cached_fmu(name: str):
    from fmus.native_build import cached_build
    return cached_build(name)


class BlockSlave:
    """An instance as its Python block."""

    def __init__(self, model: ModelInfo, name: str):
        from fmus.registry import make_block
        self.model, self.name = model, name
        self.block = make_block(model.name)
        self.start_time = 0.0

    def _call(self, what: str, fn, *args):
        try:
            return fn(*args)
        except Exception as e:  # any failure inside a block is the instance's failure
            raise SimulationError(self.name, f"{what} failed", f"{type(e).__name__}: {e}") from e

    def accessor(self, names: list[str]):
        casts = [CAST[self.model[n].type] for n in names]
        block = self.block
        put = None   # built on first write: outputs have a reader only
        if all(c is float for c in casts):   # the common case, cast in one C-level pass
            get = block.reader(names, float)

            def convert(xs):
                return list(map(float, xs))
        else:
            raw = block.reader(names)

            def convert(xs):
                return [cast(x) for cast, x in zip(casts, xs)]

            def get():
                return convert(raw())

        def read() -> list:
            return self._call("fmi2Get", get)

        def write(xs) -> None:
            nonlocal put
            if put is None:
                put = self._call("fmi2Set", block.writer, names)
            self._call("fmi2Set", put, convert(xs))

        return read, write

    def setup(self, start_time: float) -> None:
        self.start_time = start_time

    def enter_initialization(self) -> None:
        pass

    def exit_initialization(self) -> None:
        self._call("fmi2ExitInitializationMode", self.block.initialize, self.start_time)

    def step(self, t: float, h: float) -> None:
        self._call("fmi2DoStep", self.block.step, t, h)

    def warnings(self) -> list[str]:
        """What the block reported since the last call (the FMU sends these as fmi2Warning)."""
        return self.block.drain_warnings()

    def terminate(self) -> None:
        pass

    def close(self) -> None:
        self.block = None
