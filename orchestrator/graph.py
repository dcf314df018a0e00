"""Order of the instances from the connection graph, and algebraic loops.

Only edges into feedthrough instances constrain the order: a feedthrough instance's outputs depend
on its inputs at the same instant, so it must come after its sources. An instance without
feedthrough (the plant) breaks every cycle through it. Ties keep declaration order.
"""
from __future__ import annotations


def dependency_order(names: list[str], feedthrough: dict[str, bool], edges) -> tuple[list[str], list[str] | None]:
    """(order, None), or (partial order, cycle as [a, b, ..., a]) when feedthrough instances form a loop.

    `edges` are (source, target) instance pairs.
    """
    needs = {n: set() for n in names}
    for s, t in edges:
        if feedthrough[t] and s != t:
            needs[t].add(s)
        elif feedthrough[t]:
            return [], [t, t]
    order, done = [], set()
    while len(order) < len(names):
        ready = [n for n in names if n not in done and needs[n] <= done]
        if not ready:
            return order, _cycle({n: needs[n] - done for n in names if n not in done})
        order.append(ready[0])
        done.add(ready[0])
    return order, None


def _cycle(needs: dict[str, set[str]]) -> list[str]:
    """A cycle in a graph where every node has a predecessor: walk back until a node repeats."""
    node, seen = next(iter(needs)), []
    while node not in seen:
        seen.append(node)
        node = sorted(needs[node])[0]
    loop = seen[seen.index(node):] + [node]
    return loop[::-1]  # in the direction of the data flow
