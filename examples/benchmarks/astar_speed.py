"""Path search speed on a full apartment floor grid (0.05 m cells), ours against networkx.

Ours: `models.navigation.GridPlanner` (scipy's compiled Dijkstra on the grid's edges), on the agent's
planning space (footprint + margin) with its clearance cost; the peer in the same run: networkx's
`astar_path` (Euclidean heuristic) on the same edges. Prints one JSON line: grid shape,
traversable cells, build times, median / max query times of both, the plan-with-thinning time, and
whether both found paths of the same cost.
"""
from __future__ import annotations

import json
import math
import time

import networkx as nx
import numpy as np

from models.agent.hierarchy import COMFORT, PLAN_MARGIN, ROUTE_PENALTY
from models.navigation import FreeSpace, GridPlanner, clearance_cost, grid_graph, plan_waypoints
from tasks.context import layout_context


def _path_cost(graph: nx.Graph, path: list[int]) -> float:
    return sum(graph[a][b]["weight"] for a, b in zip(path, path[1:]))


def main(macro: int = 3, micro: int = 0, queries: int = 30, seed: int = 0) -> dict:
    grid = layout_context(macro, micro).grid
    t0 = time.perf_counter()
    space = FreeSpace(grid, margin_cells=PLAN_MARGIN / grid.resolution)
    cost = clearance_cost(space, COMFORT, ROUTE_PENALTY)
    t1 = time.perf_counter()
    planner = GridPlanner(space, cost)
    t2 = time.perf_counter()
    graph = grid_graph(np.asarray(space.traversable), grid.resolution, cost)
    t3 = time.perf_counter()
    nx_ = grid.shape[1]

    def heuristic(a: int, b: int) -> float:
        (ay, ax), (by, bx) = divmod(a, nx_), divmod(b, nx_)
        return grid.resolution * math.hypot(ay - by, ax - bx)

    cells = np.argwhere(space.main)
    rng = np.random.default_rng(seed)
    ours, peer, plan, same = [], [], [], True
    for _ in range(queries):
        a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        t = time.perf_counter()
        path = planner.cells(tuple(a), tuple(b))
        ours.append(time.perf_counter() - t)
        t = time.perf_counter()
        reference = nx.astar_path(graph, int(a[0] * nx_ + a[1]), int(b[0] * nx_ + b[1]), heuristic=heuristic)
        peer.append(time.perf_counter() - t)
        flat = [int(y * nx_ + x) for y, x in path]
        same &= math.isclose(_path_cost(graph, flat), _path_cost(graph, reference), rel_tol=1e-9, abs_tol=1e-9)
        t = time.perf_counter()
        plan_waypoints(planner, grid.to_world(a), grid.to_world(b))
        plan.append(time.perf_counter() - t)
    row = dict(grid=list(grid.shape), resolution=grid.resolution, traversable=int(space.traversable.sum()),
               free_space_ms=1e3 * (t1 - t0), ours_build_ms=1e3 * (t2 - t1), networkx_build_ms=1e3 * (t3 - t2),
               ours_ms_median=1e3 * float(np.median(ours)), ours_ms_max=1e3 * max(ours),
               networkx_astar_ms_median=1e3 * float(np.median(peer)), networkx_astar_ms_max=1e3 * max(peer),
               plan_ms_median=1e3 * float(np.median(plan)), plan_ms_max=1e3 * max(plan), same_cost=bool(same))
    print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in row.items()}))
    return row


if __name__ == "__main__":
    main()
