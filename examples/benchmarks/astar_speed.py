"""A* speed on a full apartment floor grid (0.05 m cells): networkx astar_path on the inflated grid.

Prints one JSON line: grid shape, traversable cells, FreeSpace and grid-graph build times, and the
median / max A* query time and plan-with-thinning time over random pairs of main-component cells.
"""
from __future__ import annotations

import json
import time

import numpy as np

from models.navigation import FreeSpace, GridAStar, plan_waypoints
from tasks.context import layout_context


def main(macro: int = 3, micro: int = 0, queries: int = 30, seed: int = 0) -> dict:
    grid = layout_context(macro, micro).grid
    t0 = time.perf_counter()
    space = FreeSpace(grid)
    t1 = time.perf_counter()
    planner = GridAStar(space)
    t2 = time.perf_counter()
    cells = np.argwhere(space.main)
    rng = np.random.default_rng(seed)
    search, plan = [], []
    for _ in range(queries):
        a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        t = time.perf_counter()
        planner.cells(tuple(a), tuple(b))
        search.append(time.perf_counter() - t)
        t = time.perf_counter()
        plan_waypoints(planner, grid.to_world(a), grid.to_world(b))
        plan.append(time.perf_counter() - t)
    row = dict(grid=list(grid.shape), resolution=grid.resolution, traversable=int(space.traversable.sum()),
               free_space_ms=1e3 * (t1 - t0), graph_ms=1e3 * (t2 - t1),
               astar_ms_median=1e3 * float(np.median(search)), astar_ms_max=1e3 * max(search),
               plan_ms_median=1e3 * float(np.median(plan)), plan_ms_max=1e3 * max(plan))
    print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in row.items()}))
    return row


if __name__ == "__main__":
    main()
