"""The exported graph: the factor graph plus link edges, with what the drawers need per node."""
from __future__ import annotations

import networkx as nx

from fg_engine.graph import Graph
from fg_engine.variables import Control

#: node kind -> (Graphviz shape, matplotlib marker)
SHAPES: dict[str, tuple[str, str]] = {
    "state": ("ellipse", "o"),
    "control": ("doublecircle", "8"),
    "gaussian": ("ellipse", "o"),
    "prior": ("invtriangle", "v"),
    "likelihood": ("box", "s"),
    "transition": ("diamond", "D"),
    "planner": ("hexagon", "h"),
    "factor": ("box", "p"),
}


def node_kind(graph: Graph, name: str) -> str:
    if name in graph.variables:
        variable = graph.variables[name]
        if isinstance(variable, Control):
            return "control"
        return "state" if type(variable).__name__ == "Categorical" else "gaussian"
    kind = graph.factors[name].kind
    return kind if kind in SHAPES else "factor"


def hierarchy_graph(graph: Graph) -> nx.DiGraph:
    """Directed view for exports: factor -> variable edges (kind "factor"), and one edge per link
    from its source variable to the factor it writes (kind "link"). Nodes carry level and kind."""
    base = graph.to_networkx()
    out = nx.DiGraph(name=graph.name)
    for name, data in base.nodes(data=True):
        out.add_node(name, **data, shape_kind=node_kind(graph, name))
    for a, b in base.edges():
        factor, variable = (a, b) if a in graph.factors else (b, a)
        out.add_edge(factor, variable, kind="factor")
    for link in graph.links:
        source = getattr(link, "control", None)
        target = getattr(link, "prior", None)
        if source is not None and target is not None:
            out.add_edge(source.name, target.name, kind="link", label=link.name)
    return out


def level_tree(graph: Graph) -> dict[str | None, list[str]]:
    """parent level -> child levels (None for the top levels), in declaration order."""
    children: dict[str | None, list[str]] = {}
    for level in graph.levels.values():
        children.setdefault(level.parent, []).append(level.name)
    return children
