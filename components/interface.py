"""Signal interfaces, defined once: names, types, units, causality, start values.

The FMU adapters (fmus/), the in-process backend of the orchestrator and the
generated docs all read these objects, so a name or unit is written in one place.
Names follow FMI's structured convention: ``load.x[1]``, ``load.R[1,2]``, ``quad[3].f``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence

CAUSALITIES = ("parameter", "input", "output")
TYPES = ("Real", "Integer", "Boolean", "String")


@dataclass(frozen=True)
class Variable:
    name: str
    causality: str
    start: float | int | bool | str
    unit: str = ""
    description: str = ""
    type: str = "Real"

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"{self.name}: causality {self.causality!r} not in {CAUSALITIES}")
        if self.type not in TYPES:
            raise ValueError(f"{self.name}: type {self.type!r} not in {TYPES}")


@dataclass(frozen=True)
class Interface:
    """What one component exposes.

    `feedthrough` says whether outputs depend directly on inputs at the same
    instant (controllers: yes; the plant: no). Importers read it from the
    ModelStructure so they see no false algebraic loop. `tracking` names the
    outputs that are tracking errors (the load controller's e_x): a run whose
    scenario has no [metrics] scores those it records.
    """

    model_name: str
    description: str
    variables: tuple[Variable, ...]
    feedthrough: bool
    default_step: float = 1e-3
    default_stop: float = 10.0
    tracking: tuple[str, ...] = ()
    _index: dict = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        names = [v.name for v in self.variables]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"{self.model_name}: duplicate variable names {sorted(dup)}")
        object.__setattr__(self, "_index", {v.name: v for v in self.variables})
        bad = [n for n in self.tracking if n not in self._index or self._index[n].causality != "output"]
        if bad:
            raise ValueError(f"{self.model_name}: tracking errors {bad} are not outputs")

    def __getitem__(self, name: str) -> Variable:
        return self._index[name]

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def of(self, causality: str) -> list[Variable]:
        return [v for v in self.variables if v.causality == causality]

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]


def vec(prefix: str, n: int = 3) -> list[str]:
    """['p[1]', 'p[2]', ...]"""
    return [f"{prefix}[{i + 1}]" for i in range(n)]


def mat(prefix: str, rows: int = 3, cols: int = 3) -> list[str]:
    """Row-major names 'p[i,k]'."""
    return [f"{prefix}[{i + 1},{k + 1}]" for i in range(rows) for k in range(cols)]


def variables(names: Sequence[str], causality: str, starts: Iterable, unit: str,
              description: str, type: str = "Real") -> list[Variable]:
    """One Variable per name, sharing unit and description."""
    return [Variable(n, causality, s, unit, description, type) for n, s in zip(names, starts, strict=True)]


# The implementation a backend runs for an instance (the blocks themselves are the numpy one)
KERNELS = ("native", "numpy")
KERNEL_DOC = ("which implementation computes the steps: 'native' (compiled C, components/native/) or "
              "'numpy' (the reference implementation; same results to rounding)")


def check_kernel(value) -> str:
    """What the C models say of a `kernel` that is not one of KERNELS, after their own parameters."""
    from .errors import ParameterError
    if value not in KERNELS:
        raise ParameterError("kernel", f"{value!r} is not one of {', '.join(KERNELS)}")
    return value


def kernel_variable(default: str = "native") -> Variable:
    """The `kernel` parameter: read by the backends when they set an instance up, never by a block."""
    return Variable("kernel", "parameter", default, "", KERNEL_DOC, "String")
