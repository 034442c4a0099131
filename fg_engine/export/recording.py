"""A rerun recording of the hierarchy, fully offline: `GraphNodes` / `GraphEdges` per level under
`graph/<level>`, all nodes and edges (links included) under `graph/all`, and the level hierarchy
under `hierarchy`. Read it back with `rerun rrd print FILE`."""
from __future__ import annotations

from fg_engine.export.layout import hierarchy_graph
from fg_engine.export.picture import COLOURS, positions
from fg_engine.graph import Graph


def _hex(colour: str) -> tuple[int, int, int]:
    return tuple(int(colour[i:i + 2], 16) for i in (1, 3, 5))


def log_graph(rec, graph: Graph, root: str = "graph") -> None:
    """Log `graph` into the open rerun stream `rec`: `<root>/<level>`, `<root>/all` and
    `<root>/hierarchy` (an episode recording puts the agent's graph beside its other entities)."""
    import rerun as rr

    view = hierarchy_graph(graph)
    pos = positions(graph, view)

    def log_nodes(entity: str, names: list[str]) -> None:
        rec.log(entity, rr.GraphNodes(names, labels=names, positions=[pos[n] * 60 for n in names],
                                      colors=[_hex(COLOURS[view.nodes[n]["shape_kind"]]) for n in names]),
                static=True)

    for level in graph.levels:
        names = [n for n, d in view.nodes(data=True) if d["level"] == level]
        log_nodes(f"{root}/{level}", names)
        edges = [(a, b) for a, b, d in view.edges(data=True) if d["kind"] == "factor" and a in names]
        rec.log(f"{root}/{level}", rr.GraphEdges(edges, graph_type="undirected"), static=True)
    log_nodes(f"{root}/all", list(view.nodes))
    rec.log(f"{root}/all", rr.GraphEdges(list(view.edges), graph_type="directed"), static=True)
    hierarchy = graph.hierarchy()
    rec.log(f"{root}/hierarchy", rr.GraphNodes(list(hierarchy.nodes), labels=list(hierarchy.nodes)), static=True)
    rec.log(f"{root}/hierarchy", rr.GraphEdges(list(hierarchy.edges), graph_type="directed"), static=True)


def save_rrd(graph: Graph, path: str) -> None:
    """A recording of `graph` alone: `graph/<level>`, `graph/all` and `hierarchy`."""
    import rerun as rr

    rec = rr.RecordingStream(application_id=f"aif_graph_{graph.name}")
    rec.save(path)
    log_graph(rec, graph, root="graph")
    hierarchy = graph.hierarchy()
    rec.log("hierarchy", rr.GraphNodes(list(hierarchy.nodes), labels=list(hierarchy.nodes)), static=True)
    rec.log("hierarchy", rr.GraphEdges(list(hierarchy.edges), graph_type="directed"), static=True)
    rec.flush()
    rec.disconnect()
