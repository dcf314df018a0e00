"""Global signal names, which the default connection rule matches.

Every input and output has a global name. For an ordinary instance it is the variable's own name.
An instance declared with `index = j` (one of several copies of a model, e.g. the attitude
controller of quadrotor j) renames its variables by the first matching entry of the scenario's
`indexed_names` table, local-name pattern -> global-name template, where each '*' carries over
what it matched and {index} becomes j. Names that match no entry stay as they are.

The default table is this project's convention (a per-quadrotor model calls its own signals
`quad.*` and its command `u[i]`; the plant calls them `quad[j].*`, the load controller `ctrl.u[j,i]`).
It is naming only: the orchestrator knows nothing of what the signals mean.
"""
from __future__ import annotations

from .patterns import fill, match

DEFAULT_INDEXED_NAMES: tuple[tuple[str, str], ...] = (
    ("quad.*", "quad[{index}].*"),
    ("u[*]", "ctrl.u[{index},*]"),
)


def global_name(local: str, index: int | None, table) -> str:
    if index is None:
        return local
    for pattern, template in table:
        captures = match(pattern, local)
        if captures is not None:
            return fill(template, captures, index=index)
    return local
