"""Manipulators change what the master is about to set, apart from the stepping algorithm.

A manipulator is asked once per instance, `for_instance(name, input_names)`, and returns a
function `(ticks, values)` that edits the input values (in input_names order) just before they
are set, at initialisation and before every step of that instance; or None if it has nothing to do
there. The values it sees are those the connections and start values give.
"""
from __future__ import annotations


class Overrides:
    """Hold inputs at fixed values over [start, stop) (stop None: to the end), connected or not."""

    def __init__(self, overrides):
        self.overrides = tuple(overrides)

    def inputs(self, instance: str) -> list[str]:
        return [o.input for o in self.overrides if o.instance == instance]

    def for_instance(self, instance: str, input_names: list[str]):
        mine = [(input_names.index(o.input), o.value, o.start, o.stop) for o in self.overrides if o.instance == instance]
        if not mine:
            return None

        def adjust(ticks: int, values: list) -> None:
            for slot, value, start, stop in mine:
                if start <= ticks and (stop is None or ticks < stop):
                    values[slot] = value

        return adjust
