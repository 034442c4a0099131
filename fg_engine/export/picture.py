"""A PNG of the hierarchy drawn with matplotlib, laid out in layers (no randomness: the same graph
gives the same bytes).

Each level is a band, upper levels above. In a band the factors sit on the top row (labels above
them) and the variables on the bottom row (labels below), so every factor edge runs between the
rows and never through a label. Rows are ordered by barycentre sweeps to shorten edges. Links
(dashed blue) and events (dotted red) leave their node horizontally to a lane of their own right
of the bands and enter their target from its outer side; the nodes they touch sit at the right
end of their row. Edge labels stand along the lanes.
"""
from __future__ import annotations

import networkx as nx
import numpy as np

from fg_engine.export.layout import CALLER, SHAPES, anchor, emitter, hierarchy_graph
from fg_engine.graph import Graph

COLOURS = {"state": "#4c72b0", "control": "#c44e52", "gaussian": "#8172b2", "variable": "#8172b2",
           "prior": "#55a868", "likelihood": "#dd8452", "transition": "#937860", "planner": "#da8bc3",
           "observation": "#e5ae38", "gaussian_factor": "#64b5cd", "dynamics": "#8c613c", "factor": "#8c8c8c", "level": "#444444", "sink": "#444444"}
BAND = 3.6           # height of a level band (data units)
FACTOR_ROW, VARIABLE_ROW = -1.1, -2.5   # rows below a band's top
LANE = 0.55          # spacing of the link / event lanes
INCH = 1.0           # inches per horizontal data unit
CHAR = 0.075         # width of one label character (fontsize 8) in data units


def label(view: nx.DiGraph, name: str) -> str:
    """A node's label inside its band: the name without its level's prefix (the band says it)."""
    prefix = f"{view.nodes[name]['level']}."
    return name[len(prefix):] if name.startswith(prefix) and len(name) > len(prefix) else name


def _side_labelled(row: list[str], ends: set[str]) -> set[str]:
    """Link or event ends that are not the last of their row: their lines enter from above or
    below, so their labels go to their left."""
    last = [n for n in row if n in ends]
    return set(last[:-1])


def _external(view: nx.DiGraph) -> set[str]:
    return {n for a, b, d in view.edges(data=True) if d["kind"] != "factor" for n in (a, b)}


def _ordered_rows(graph: Graph, view: nx.DiGraph, level: str) -> tuple[list[str], list[str]]:
    """(factors, variables) of a level, ordered by barycentre sweeps; link and event ends last."""
    variables = [v.name for v in graph.level_variables(level)]
    factors = [f.name for f in graph.level_factors(level)]
    undirected = view.to_undirected(as_view=True)

    def sweep(row: list[str], fixed: list[str]) -> list[str]:
        where = {n: i for i, n in enumerate(fixed)}
        def centre(n: str) -> float:
            xs = [where[m] for m in undirected.neighbors(n) if m in where]
            return float(np.mean(xs)) if xs else float(len(fixed))
        return sorted(row, key=lambda n: (centre(n), row.index(n)))

    for _ in range(2):
        factors = sweep(factors, variables)
        variables = sweep(variables, factors)
    ends = _external(view)
    last = lambda row: [n for n in row if n not in ends] + [n for n in row if n in ends]  # noqa: E731
    return last(factors), last(variables)


def positions(graph: Graph, view: nx.DiGraph) -> dict[str, np.ndarray]:
    """Layered positions of every node of `view` (levels top-down, see the module docstring)."""
    rows = {lv.name: _ordered_rows(graph, view, lv.name) for lv in graph.levels_top_down()}
    ends = _external(view)

    def slots(row: list[str]) -> list[tuple[float, float]]:
        """(slot width, node offset in its slot): wide enough for the label beside or below it."""
        side = _side_labelled(row, ends)
        out = []
        for name in row:
            text = CHAR * len(label(view, name))
            out.append((text + 0.55, text + 0.3) if name in side else (max(0.9, text + 0.3), None))
        return [(w, w / 2 if off is None else off) for w, off in out]

    widths = {lv: [sum(w for w, _ in slots(row)) for row in pair] for lv, pair in rows.items()}
    width = max([max(ws) for ws in widths.values()] + [1.0])
    pos: dict[str, np.ndarray] = {}
    for band, level in enumerate(graph.levels_top_down()):
        top = -band * BAND
        for row, y, row_width in zip(rows[level.name], (FACTOR_ROW, VARIABLE_ROW), widths[level.name]):
            left = (width - row_width) / 2.0 - 0.5
            for name, (w, offset) in zip(row, slots(row)):
                pos[name] = np.array([left + offset, top + y])
                left += w
        for name, dy in ((anchor(level.name), 0.25), (emitter(level.name), -0.25)):
            if name in view:   # on the band's right border, clear of the rows
                pos[name] = np.array([width - 0.4, top - BAND / 2 + 0.1 + dy])
    if CALLER in view:
        pos[CALLER] = np.array([width - 0.4, 0.9])
    return pos


def _route(view: nx.DiGraph, pos: dict[str, np.ndarray], a: str, b: str, lane_x: float, shift: float) -> np.ndarray:
    """Polyline from a to b through the lane at x = lane_x (see the module docstring); a line that
    enters from above or below runs `shift` further out, so that two of them never coincide."""
    def side(n: str) -> list[np.ndarray]:
        x, y = pos[n]
        same_row = [m for m in pos if m != n and abs(pos[m][1] - y) < 1e-9 and pos[m][0] > x]
        if not same_row or view.nodes[n]["kind"] in ("level", "sink"):
            return [np.array([x, y]), np.array([lane_x, y])]
        outer = y + 0.6 + shift if np.isclose((y - FACTOR_ROW) % BAND, 0.0) else y - 0.6 - shift
        return [np.array([x, y]), np.array([x, outer]), np.array([lane_x, outer])]
    start, end = side(a), side(b)[::-1]
    return np.array(start + end)


def _label_side(view: nx.DiGraph, pos: dict[str, np.ndarray], n: str) -> bool:
    """Whether a node's label goes beside it (a link or event enters it from above or below)."""
    x, y = pos[n]
    return n in _external(view) and any(m != n and abs(pos[m][1] - y) < 1e-9 and pos[m][0] > x for m in pos)


def save_png(graph: Graph, path: str, dpi: int = 120) -> None:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyBboxPatch

    view = hierarchy_graph(graph)
    pos = positions(graph, view)
    external = [(a, b, d) for a, b, d in view.edges(data=True) if d["kind"] != "factor"]
    drawn = [n for n in pos if view.nodes[n]["kind"] not in ("level", "sink")]
    half = {n: CHAR * len(label(view, n)) / 2 for n in drawn}
    box_left = min([pos[n][0] - half[n] for n in drawn] + [0.0]) - 0.3
    width = max([pos[n][0] for n in pos if n not in drawn] + [pos[n][0] + half[n] for n in drawn] + [0.0]) + 0.1
    lanes = {(a, b): width + 0.6 + k * LANE for k, (a, b, _) in enumerate(external)}
    right = max(lanes.values(), default=width) + 0.5
    fig, ax = plt.subplots(figsize=(INCH * (right - box_left + 0.2) + 2.2, 0.8 * BAND * max(1, len(graph.levels)) + 1.2))
    for band, level in enumerate(graph.levels_top_down()):
        top = -band * BAND
        ax.add_patch(FancyBboxPatch((box_left, top - BAND + 0.45), width - box_left, BAND - 0.55,
                                    boxstyle="round,pad=0.02", fc="#f4f4f4", ec="#999999", zorder=0))
        ax.text(box_left + 0.05, top - 0.05, f"level {level.name} ({type(level.clock).__name__})", va="top", fontsize=10)
    for a, b, data in view.edges(data=True):
        if data["kind"] == "factor":
            ax.plot(*zip(pos[a], pos[b]), color="#bbbbbb", lw=1, zorder=1)
    for a, b, data in external:
        line = _route(view, pos, a, b, lanes[(a, b)], 0.12 * (list(lanes).index((a, b)) % 5))
        link = data["kind"] == "link"
        colour, style = ("blue", "--") if link else ("#c0392b", ":")
        ax.plot(line[:-1, 0], line[:-1, 1], color=colour, ls=style, lw=1.5, zorder=1)
        ax.annotate("", xy=line[-1], xytext=line[-2],
                    arrowprops=dict(arrowstyle="-|>", color=colour, ls=style, lw=1.5, shrinkB=9), zorder=1)
        ys = [p[1] for p in line if np.isclose(p[0], lanes[(a, b)])]
        ax.text(lanes[(a, b)] + 0.06, float(np.mean(ys)), data["label"], rotation=90, ha="left", va="center",
                fontsize=7, color=colour, zorder=3)
    for kind, (_, marker) in SHAPES.items():
        names = [n for n, d in view.nodes(data=True) if d["shape_kind"] == kind]
        if not names or kind in ("level", "sink"):
            continue
        xy = np.array([pos[n] for n in names])
        ax.scatter(xy[:, 0], xy[:, 1], marker=marker, s=380, c=COLOURS[kind], zorder=2, edgecolors="k")
    for name, data in view.nodes(data=True):
        x, y = pos[name]
        if data["shape_kind"] == "level":
            ax.plot([x], [y], "o", color=COLOURS["level"], ms=5, zorder=2)
        elif data["shape_kind"] == "sink":
            ax.text(x, y, "caller (sink)", ha="center", va="center", fontsize=8, zorder=3,
                    bbox=dict(fc="white", ec="#444444"))
        elif _label_side(view, pos, name):
            ax.text(x - 0.24, y, label(view, name), ha="right", va="center", fontsize=8, zorder=3)
        elif data["bipartite"] == 1:
            ax.text(x, y + 0.3, label(view, name), ha="center", va="bottom", fontsize=8, zorder=3)
        else:
            ax.text(x, y - 0.3, label(view, name), ha="center", va="top", fontsize=8, zorder=3)
    present = {d["shape_kind"] for _, d in view.nodes(data=True)} - {"level", "sink"}
    handles = [Line2D([], [], marker=m, ls="", color=COLOURS[k], mec="k", ms=10, label=k)
               for k, (_, m) in SHAPES.items() if k in present]
    kinds = {d["kind"] for _, _, d in external}
    if any(d["shape_kind"] == "level" for _, d in view.nodes(data=True)):
        handles.append(Line2D([], [], marker="o", ls="", color=COLOURS["level"], ms=5, label="a level as a whole"))
    if "link" in kinds:
        handles.append(Line2D([], [], color="blue", ls="--", label="link between levels"))
    if "event" in kinds:
        handles.append(Line2D([], [], color="#c0392b", ls=":", label="event (up)"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, framealpha=0.9)
    ax.set_title(f"factor graph {graph.name!r}")
    ax.set_xlim(box_left - 0.2, right)
    ax.set_ylim(-BAND * max(1, len(graph.levels)) + 0.3, 1.3 if CALLER in view else 0.1)
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi, metadata={"Software": None})
    plt.close(fig)
