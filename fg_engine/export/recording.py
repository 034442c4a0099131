"""A rerun recording of the hierarchy, fully offline: `GraphNodes` / `GraphEdges` per level under
`graph/<level>`, all nodes and edges (links included) under `graph/all`, and the level hierarchy
under `hierarchy`. Read it back with `rerun rrd print FILE`."""
from __future__ import annotations

from fg_engine.export.layout import hierarchy_graph
from fg_engine.export.picture import COLOURS, positions
from fg_engine.graph import Graph


def _hex(colour: str) -> tuple[int, int, int]:
    return tuple(int(colour[i:i + 2], 16) for i in (1, 3, 5))


def save_rrd(graph: Graph, path: str) -> None:
    import rerun as rr

    view = hierarchy_graph(graph)
    pos = positions(graph, view)
    rec = rr.RecordingStream(application_id=f"aif_graph_{graph.name}")
    rec.save(path)

    def log_nodes(entity: str, names: list[str]) -> None:
        rec.log(entity, rr.GraphNodes(names, labels=names, positions=[pos[n] * 60 for n in names],
                                      colors=[_hex(COLOURS[view.nodes[n]["shape_kind"]]) for n in names]))

    for level in graph.levels:
        names = [n for n, d in view.nodes(data=True) if d["level"] == level]
        log_nodes(f"graph/{level}", names)
        edges = [(a, b) for a, b, d in view.edges(data=True) if d["kind"] == "factor" and a in names]
        rec.log(f"graph/{level}", rr.GraphEdges(edges, graph_type="undirected"))
    log_nodes("graph/all", list(view.nodes))
    rec.log("graph/all", rr.GraphEdges(list(view.edges), graph_type="directed"))
    hierarchy = graph.hierarchy()
    rec.log("hierarchy", rr.GraphNodes(list(hierarchy.nodes), labels=list(hierarchy.nodes)))
    rec.log("hierarchy", rr.GraphEdges(list(hierarchy.edges), graph_type="directed"))
    rec.flush()
    rec.disconnect()
