"""Exports of a graph's hierarchy: networkx, Graphviz DOT text, a PNG picture, a rerun recording.

All four show the same thing: variables and factors (factor kinds as shapes), grouped into
levels (nested clusters following `parent`), and the links between levels. matplotlib and
rerun are imported only by the exporter that needs them.
"""
from fg_engine.export.dot import to_dot
from fg_engine.export.layout import hierarchy_graph
from fg_engine.export.picture import save_png
from fg_engine.export.recording import save_rrd

__all__ = ["hierarchy_graph", "save_png", "save_rrd", "to_dot"]


def export(graph, path: str) -> str:
    """Write `graph` to `path`, the format chosen by its suffix (.dot, .png, .rrd)."""
    from pathlib import Path

    from fg_engine.errors import ModelError

    suffix = Path(path).suffix.lower()
    if suffix == ".dot":
        Path(path).write_text(to_dot(graph))
    elif suffix == ".png":
        save_png(graph, path)
    elif suffix == ".rrd":
        save_rrd(graph, path)
    else:
        raise ModelError(f"cannot export graph {graph.name!r} to {path!r}: use a .dot, .png or .rrd suffix")
    return path
