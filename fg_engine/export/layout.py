"""The exported graph: the factor graph plus link and event edges, with what drawers need per node.

Nodes: every variable and factor (attributes level, type, kind, shape_kind); a level anchor
`level:<name>` for each level that a link leaves or enters as a whole (a link that names no
node), `events:<name>` for each level with event sources; `caller` when some event goes to a declared sink. Edges: kind "factor"
(factor -> variable), "link" (what a link reads -> what it writes) and "event" (the emitting
level -> each factor bound to the modality's port, or `caller`), the last two with a label.
"""
from __future__ import annotations

import networkx as nx

from fg_engine.graph import Graph
from fg_engine.variables import Categorical, Control, Gaussian

#: node kind -> (Graphviz shape, matplotlib marker)
SHAPES: dict[str, tuple[str, str]] = {
    "state": ("ellipse", "o"),
    "control": ("doublecircle", "8"),
    "gaussian": ("ellipse", "o"),
    "variable": ("ellipse", "o"),
    "prior": ("invtriangle", "v"),
    "likelihood": ("box", "s"),
    "transition": ("diamond", "D"),
    "planner": ("hexagon", "h"),
    "observation": ("house", "P"),
    "gaussian_factor": ("parallelogram", "d"),
    "dynamics": ("triangle", "^"),
    "factor": ("box", "p"),
    "level": ("point", "."),
    "sink": ("plaintext", "."),
}

CALLER = "caller"
#: node kinds of variables; a factor whose `kind` says one of these is drawn as "<kind>_factor"
VARIABLE_KINDS = ("state", "control", "gaussian", "variable")


def anchor(level: str) -> str:
    """The node standing for a whole level at a link's end."""
    return f"level:{level}"


def emitter(level: str) -> str:
    """The node standing for a whole level as the source of its events."""
    return f"events:{level}"


def node_kind(graph: Graph, name: str) -> str:
    if name in graph.variables:
        variable = graph.variables[name]
        if isinstance(variable, Control):
            return "control"
        if isinstance(variable, Categorical):
            return "state"
        return "gaussian" if isinstance(variable, Gaussian) else "variable"
    kind = graph.factors[name].kind
    kind = f"{kind}_factor" if kind in VARIABLE_KINDS else kind
    return kind if kind in SHAPES else "factor"


def _add_anchor(out: nx.DiGraph, level: str, name: str | None = None) -> str:
    name = anchor(level) if name is None else name
    if name not in out:
        out.add_node(name, level=level, type="Level", kind="level", shape_kind="level")
    return name


def hierarchy_graph(graph: Graph) -> nx.DiGraph:
    """Directed view for exports (see the module docstring)."""
    base = graph.to_networkx()
    out = nx.DiGraph(name=graph.name)
    for name, data in base.nodes(data=True):
        out.add_node(name, **data, shape_kind=node_kind(graph, name))
    for a, b in base.edges():
        factor, variable = (a, b) if a in graph.factors else (b, a)
        out.add_edge(factor, variable, kind="factor")
    for link in graph.links:
        source = link.reads() if link.reads() in out else _add_anchor(out, link.source)
        target = link.writes() if link.writes() in out else _add_anchor(out, link.target)
        out.add_edge(source, target, kind="link", label=link.name)
    events: dict[tuple[str, str], list[str]] = {}
    for level in graph.levels.values():
        for source in level.event_sources:
            for modality in source.modalities():
                targets = [f.name for f in graph.port_factors(modality)]
                if not targets and modality in graph.sinks():
                    out.add_node(CALLER, level="", type="Caller", kind="sink", shape_kind="sink")
                    targets = [CALLER]
                for target in targets:
                    events.setdefault((_add_anchor(out, level.name, emitter(level.name)), target), []).append(modality)
    for (start, target), modalities in events.items():
        counts = {m: modalities.count(m) for m in modalities}
        label = ", ".join(m if n == 1 else f"{m} x{n}" for m, n in counts.items())
        out.add_edge(start, target, kind="event", label=f"event {label}")
    return out


def level_tree(graph: Graph) -> dict[str | None, list[str]]:
    """parent level -> child levels (None for the top levels), in declaration order."""
    children: dict[str | None, list[str]] = {}
    for level in graph.levels.values():
        children.setdefault(level.parent, []).append(level.name)
    return children
