"""The `direct` backend: the registered blocks stepped in this process (fmus.registry.make_block)."""
from __future__ import annotations

from ..errors import ScenarioError, SimulationError
from ..models import CAST, ModelInfo, from_interface


class DirectBackend:
    def __init__(self, scenario):
        self.scenario = scenario

    def model(self, name: str, key: str) -> ModelInfo:
        from fmus.registry import FMUS, known, make_block
        if not known(name):
            raise ScenarioError(self.scenario.where(), key, f"unknown model '{name}'; registered: {', '.join(FMUS)}")
        return from_interface(make_block(name).interface)

    def instantiate(self, model: ModelInfo, name: str) -> "BlockSlave":
        return BlockSlave(model, name)

    def close(self) -> None:
        pass


class BlockSlave:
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
