"""The order levels run in: upper levels first, declaration order between levels that neither
sits above the other.

`top_down(levels, edges)` is networkx's lexicographical_topological_sort keyed by declaration index
(of all the nodes whose upper levels are placed, the first declared goes next), on the standard
library's `graphlib`: the scheduler needs no networkx at import or at its first tick (importing it
took 0.14 s of a process's first control tick). `graphlib.CycleError` for a cyclic hierarchy.
"""
from __future__ import annotations

import heapq
from graphlib import TopologicalSorter
from typing import Iterable, Sequence


def top_down(levels: Sequence[str], edges: Iterable[tuple[str, str]]) -> list[str]:
    """levels in declaration order; edges (upper, lower). Raises graphlib.CycleError on a cycle."""
    index = {name: k for k, name in enumerate(levels)}
    sorter = TopologicalSorter({name: () for name in levels})
    for upper, lower in edges:
        sorter.add(lower, upper)
    sorter.prepare()
    ready = [(index[name], name) for name in sorter.get_ready()]
    heapq.heapify(ready)
    order = []
    while ready:
        _, name = heapq.heappop(ready)
        order.append(name)
        sorter.done(name)
        for freed in sorter.get_ready():
            heapq.heappush(ready, (index[freed], freed))
    return order
