"""Item selection and the finiteness check of the master's hot paths (connections and records)."""
from __future__ import annotations

import math
import operator


def picker(slots: list[int]):
    """A function giving the items at `slots` of a sequence, as a tuple (itemgetter's speed, any length)."""
    if len(slots) == 1:
        only = slots[0]
        return lambda seq: (seq[only],)
    return operator.itemgetter(*slots) if slots else (lambda seq: ())


def finite_check(slots: list[int]):
    """A function giving the first of `slots` whose value in a sequence is NaN or Inf, or None.

    One C-level sum first: it is finite unless a value is not (or the sum overflows, and then the
    slot-by-slot look finds none)."""
    pick = picker(slots)

    def first_bad(seq):
        if math.isfinite(sum(pick(seq))):
            return None
        return next((k for k in slots if not math.isfinite(seq[k])), None)
    return first_bad
