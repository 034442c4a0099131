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


def with_events_and_a_goal_link() -> Model:
    """`tiny` plus an event from the bottom level up to `seen2` on top, a sink for the caller and
    a GoalAverage link (a link that names no node: drawn between the level anchors)."""
    from fg_engine import Event, Gaussian
    from fg_engine.continuous import Attractor, DynamicsFactor, GoalAverage, GoalReached
    from fg_engine.discrete import WhenBelief

    m = Model("events")
    with m.level("top", clock="event"):
        mode = m.categorical("mode", ["a", "b"])
        m.likelihood("seen2", of=mode, table=np.eye(2))
    with m.level("bottom", parent="top"):
        x = m.categorical("x", 2)
        m.emit(WhenBelief(x, ["1"], 0.9, Event("seen2", 1)))
        y = m.add_variable(Gaussian("y", dim=2, order=2))
        attractor = Attractor(2, 1.0)
        m.add_factor(DynamicsFactor("dyn", y, [(attractor, ())], 1.0))
        m.emit(GoalReached("arrived", lambda g: 0.0, 0.1, 1), to_caller=True)
    m.graph.add_link(GoalAverage("goal", mode, attractor, "bottom", np.zeros((2, 2))))
    return m


def test_every_link_kind_and_every_event_is_an_edge() -> None:
    view = hierarchy_graph(with_events_and_a_goal_link().build())
    edges = {(a, b, d["kind"]) for a, b, d in view.edges(data=True) if d["kind"] != "factor"}
    assert edges == {("level:top", "level:bottom", "link"), ("events:bottom", "A[seen2]", "event"),
                     ("events:bottom", "caller", "event")}
    assert view.nodes["y"]["shape_kind"] == "gaussian" and view.nodes["x"]["shape_kind"] == "state"
    text = to_dot(with_events_and_a_goal_link().build())
    assert '"events:bottom" -> "A[seen2]" [style=dotted' in text and '"level:top" -> "level:bottom" [style=dashed' in text


def test_png_is_the_same_bytes_on_two_runs(tmp_path) -> None:
    from fg_engine.export import save_png

    paths = [tmp_path / "a.png", tmp_path / "b.png"]
    for path in paths:
        save_png(with_events_and_a_goal_link().build(), str(path))
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_layered_rows_keep_factors_above_variables_and_link_ends_last() -> None:
    from fg_engine.export.picture import positions

    graph = tiny().build()
    view = hierarchy_graph(graph)
    pos = positions(graph, view)
    for level in graph.levels:
        factor_y = {pos[f.name][1] for f in graph.level_factors(level)}
        variable_y = {pos[v.name][1] for v in graph.level_variables(level)}
        assert len(factor_y) == 1 and len(variable_y) == 1 and factor_y.pop() > variable_y.pop()
    assert pos["pick"][0] == max(pos[v.name][0] for v in graph.level_variables("top"))
    assert pos["D[x]"][0] == max(pos[f.name][0] for f in graph.level_factors("bottom"))
