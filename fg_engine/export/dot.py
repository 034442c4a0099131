"""Graphviz DOT text: one cluster per level, nested as the levels are; shapes by node kind; links
dashed blue, events dotted red (from the emitting level's anchor point to the port's factors)."""
from __future__ import annotations

from fg_engine.export.layout import CALLER, SHAPES, hierarchy_graph, level_tree
from fg_engine.graph import Graph


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(graph: Graph) -> str:
    view = hierarchy_graph(graph)
    children = level_tree(graph)
    lines = [f"digraph {_quote(graph.name)} {{", "  compound=true;", "  node [fontsize=10];"]

    def emit(level: str, depth: int) -> None:
        pad = "  " * depth
        lines.append(f"{pad}subgraph {_quote('cluster_' + level)} {{")
        lines.append(f"{pad}  label={_quote(f'{level} ({type(graph.levels[level].clock).__name__})')};")
        for name, data in view.nodes(data=True):
            if data["level"] == level:
                shape = SHAPES[data["shape_kind"]][0]
                lines.append(f"{pad}  {_quote(name)} [shape={shape}, tooltip={_quote(data['type'])}];")
        for child in children.get(level, []):
            emit(child, depth + 1)
        lines.append(f"{pad}}}")

    for top in children.get(None, []):
        emit(top, 1)
    if CALLER in view:
        lines.append(f"  {_quote(CALLER)} [shape=plaintext, label={_quote('caller (sink)')}];")
    for a, b, data in view.edges(data=True):
        if data["kind"] == "link":
            lines.append(f"  {_quote(a)} -> {_quote(b)} [style=dashed, color=blue, label={_quote(data['label'])}];")
        elif data["kind"] == "event":
            lines.append(f"  {_quote(a)} -> {_quote(b)} [style=dotted, color=red, label={_quote(data['label'])}];")
        else:
            lines.append(f"  {_quote(a)} -> {_quote(b)} [arrowhead=none];")
    lines.append("}")
    return "\n".join(lines) + "\n"
