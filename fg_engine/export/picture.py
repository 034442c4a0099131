"""A PNG of the hierarchy drawn with matplotlib: levels as boxes (top level at the top), factor
kinds as marker shapes, factor edges grey, links between levels dashed blue."""
from __future__ import annotations

import networkx as nx
import numpy as np

from fg_engine.export.layout import SHAPES, hierarchy_graph
from fg_engine.graph import Graph

COLOURS = {"state": "#4c72b0", "control": "#c44e52", "gaussian": "#8172b2", "prior": "#55a868",
           "likelihood": "#dd8452", "transition": "#937860", "planner": "#da8bc3", "factor": "#8c8c8c"}


def positions(graph: Graph, view: nx.DiGraph) -> dict[str, np.ndarray]:
    """Each level in its own horizontal band, upper levels above; a spring layout inside a band."""
    pos: dict[str, np.ndarray] = {}
    for row, level in enumerate(graph.levels_top_down()):
        nodes = [n for n, d in view.nodes(data=True) if d["level"] == level.name]
        if not nodes:
            continue
        sub = view.subgraph(nodes).to_undirected()
        inner = nx.spring_layout(sub, seed=0) if len(nodes) > 1 else {nodes[0]: np.zeros(2)}
        for name, xy in inner.items():
            pos[name] = np.array([xy[0] * 4.0, -row * 4.0 + xy[1] * 1.2])
    return pos


def save_png(graph: Graph, path: str, dpi: int = 120) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyBboxPatch

    view = hierarchy_graph(graph)
    pos = positions(graph, view)
    fig, ax = plt.subplots(figsize=(12.5, 3.2 * max(1, len(graph.levels))))
    for level in graph.levels_top_down():
        pts = np.array([pos[n] for n, d in view.nodes(data=True) if d["level"] == level.name] or [[0, 0]])
        lo, hi = pts.min(axis=0) - [0.9, 0.8], pts.max(axis=0) + [0.9, 0.8]
        ax.add_patch(FancyBboxPatch(lo, *(hi - lo), boxstyle="round,pad=0.05", fc="#f4f4f4", ec="#999999"))
        ax.text(lo[0], hi[1], f" level {level.name} ({type(level.clock).__name__})", va="bottom", fontsize=10)
    for a, b, data in view.edges(data=True):
        xs, ys = zip(pos[a], pos[b])
        if data["kind"] == "link":
            ax.annotate("", xy=pos[b], xytext=pos[a],
                        arrowprops=dict(arrowstyle="->", color="blue", ls="--", lw=1.5))
        else:
            ax.plot(xs, ys, color="#bbbbbb", lw=1, zorder=1)
    for kind, (_, marker) in SHAPES.items():
        names = [n for n, d in view.nodes(data=True) if d["shape_kind"] == kind]
        if names:
            xy = np.array([pos[n] for n in names])
            ax.scatter(xy[:, 0], xy[:, 1], marker=marker, s=420, c=COLOURS[kind], zorder=2, edgecolors="k")
            for n, (x, y) in zip(names, xy):
                ax.text(x, y - 0.42, n, ha="center", va="top", fontsize=8, zorder=3)
    present = {d["shape_kind"] for _, d in view.nodes(data=True)}
    handles = [Line2D([], [], marker=m, ls="", color=COLOURS[k], mec="k", ms=10, label=k)
               for k, (_, m) in SHAPES.items() if k in present]
    if graph.links:
        handles.append(Line2D([], [], color="blue", ls="--", label="link between levels"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, framealpha=0.9)
    ax.set_title(f"factor graph {graph.name!r}")
    ax.set_aspect("auto")
    ax.axis("off")
    ax.autoscale_view()
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
