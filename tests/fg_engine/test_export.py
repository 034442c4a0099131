"""Exports of the graph: the networkx views every drawer uses."""
from __future__ import annotations

import networkx as nx
import numpy as np

from fg_engine import Model
from fg_engine.export import hierarchy_graph, to_dot


def tiny() -> Model:
    m = Model("tiny")
    with m.level("top", clock="event"):
        mode = m.categorical("mode", ["a", "b"])
        pick = m.control("pick", ["a", "b"])
        m.transition(mode, given=(mode,), by=pick, table=np.stack([np.eye(2)] * 2, axis=-1))
    with m.level("bottom", parent="top"):
        x = m.categorical("x", 2)
        m.likelihood("seen", of=x, table=np.eye(2))
    m.link_prior(pick, x, np.eye(2))
    return m


def test_networkx_is_bipartite_with_levels_and_kinds() -> None:
    graph = tiny().build()
    g = graph.to_networkx()
    variables = {n for n, d in g.nodes(data=True) if d["bipartite"] == 0}
    assert variables == {"mode", "pick", "x"}
    assert nx.is_bipartite(g)
    assert g.nodes["A[seen]"]["kind"] == "likelihood" and g.nodes["A[seen]"]["level"] == "bottom"
    assert set(g.neighbors("B[mode]")) == {"mode", "pick"}


def test_hierarchy_view_adds_the_link_edge() -> None:
    view = hierarchy_graph(tiny().build())
    links = [(a, b) for a, b, d in view.edges(data=True) if d["kind"] == "link"]
    assert links == [("pick", "D[x]")]
    assert view.nodes["pick"]["shape_kind"] == "control" and view.nodes["D[x]"]["shape_kind"] == "prior"


def test_dot_names_every_node_once() -> None:
    graph = tiny().build()
    text = to_dot(graph)
    for name in [*graph.variables, *graph.factors]:
        assert text.count(f'"{name}" [shape=') == 1, name
