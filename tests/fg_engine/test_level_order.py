"""fg_engine.level_order.top_down against networkx's lexicographical_topological_sort (the oracle)."""
from graphlib import CycleError

import networkx as nx
import numpy as np
import pytest

from fg_engine.level_order import top_down


def test_the_order_is_networkx_lexicographic_topological_sort_by_declaration_index():
    rng = np.random.default_rng(0)
    for _ in range(300):
        n = int(rng.integers(1, 9))
        names = [f"level{k}" for k in rng.permutation(n)]            # declaration order, not sorted names
        rank = rng.permutation(n)                                       # a hidden order keeps it acyclic
        edges = [(names[a], names[b]) for a in range(n) for b in range(n)
                 if rank[a] < rank[b] and rng.random() < 0.3]
        edges += edges[: int(rng.integers(0, 3))]                       # repeated edges change nothing
        oracle = nx.DiGraph()
        oracle.add_nodes_from(names)
        oracle.add_edges_from(edges)
        assert top_down(names, edges) == list(nx.lexicographical_topological_sort(oracle, key=names.index))


def test_a_cycle_raises():
    with pytest.raises(CycleError):
        top_down(["a", "b", "c"], [("a", "b"), ("b", "c"), ("c", "a")])
