"""Cheapest paths over the traversable cells of a FreeSpace.

The grid graph is 8-connected: nodes are flat cell indices iy * nx + ix, edges join traversable
neighbours with their centre distance (1 or sqrt 2 cells, in metres) as weight, optionally times a
per-cell cost >= 1 (the mean of the two ends); the heuristic is the Euclidean distance between cell
centres, which never overestimates, so paths are the cheapest. `clearance_cost` makes cells closer
to obstacles than a comfortable clearance dearer, so routes keep to the middle of passages (the
folded arm reaches past the footprint when the base turns).
`GridPlanner` searches the same edge lists with scipy's compiled Dijkstra (`scipy.sparse.csgraph`,
single source, stopped at no target): with the clearance cost, networkx's `astar_path` expanded
most of an apartment per query (about 0.15 s; examples/benchmarks/astar_speed.py measures both in
one run); `grid_graph` (networkx) stays for breadth-first reachability in `tasks`.
"""
from __future__ import annotations

import math

import networkx as nx
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from models.navigation.free_space import FreeSpace

#: half of the 8 neighbour offsets (the other half are the reverse edges)
_HALF_MOVES = ((0, 1), (1, -1), (1, 0), (1, 1))


class NoPathError(RuntimeError):
    """No traversable path joins the two cells."""


def clearance_cost(space: FreeSpace, comfort: float, penalty: float) -> np.ndarray:
    """Per-cell cost (ny, nx) = 1 + penalty * max(0, comfort - clearance) / comfort."""
    if not (comfort > 0 and penalty >= 0):
        raise ValueError(f"clearance cost needs comfort > 0 and penalty >= 0, got {comfort}, {penalty}")
    return 1.0 + penalty * np.clip(comfort - space.clearance, 0.0, None) / comfort


def grid_edges(free: np.ndarray, resolution: float = 1.0,
               cost: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges (src, dst, weight) of the 8-connected grid over the True cells of `free` (ny, nx),
    each once; node = flat index, weight = centre distance in metres (resolution per cell), times
    the mean `cost` (ny, nx) of its two cells when given."""
    ny, nx_ = free.shape
    sources, targets, weights = [], [], []
    for dy, dx in _HALF_MOVES:
        y0, y1 = 0, ny - dy
        x0, x1 = max(0, -dx), nx_ - max(0, dx)
        a = free[y0:y1, x0:x1] & free[y0 + dy:y1 + dy, x0 + dx:x1 + dx]
        iy, ix = np.nonzero(a)
        iy, ix = iy + y0, ix + x0
        src = iy * nx_ + ix
        dst = (iy + dy) * nx_ + (ix + dx)
        weight = np.full(len(src), resolution * math.hypot(dy, dx))
        if cost is not None:
            weight *= 0.5 * (cost.ravel()[src] + cost.ravel()[dst])
        sources.append(src), targets.append(dst), weights.append(weight)
    return np.concatenate(sources), np.concatenate(targets), np.concatenate(weights)


def grid_graph(free: np.ndarray, resolution: float = 1.0, cost: np.ndarray | None = None) -> nx.Graph:
    """The networkx graph of `grid_edges` (edge attribute `weight`), every True cell a node."""
    graph = nx.Graph()
    graph.add_nodes_from(np.flatnonzero(free).tolist())
    src, dst, weight = grid_edges(free, resolution, cost)
    graph.add_weighted_edges_from(zip(src.tolist(), dst.tolist(), weight.tolist()))
    return graph


class GridPlanner:
    """Cheapest 8-connected paths on `space.traversable` (scipy's compiled Dijkstra on the grid's
    edges); cost (ny, nx) >= 1 per cell, or None for shortest paths."""

    def __init__(self, space: FreeSpace, cost: np.ndarray | None = None) -> None:
        if cost is not None and (np.shape(cost) != space.grid.shape or not np.all(np.asarray(cost) >= 1.0)):
            raise ValueError(f"grid planner cell costs need the grid's shape {space.grid.shape} and values >= 1")
        self.space = space
        self.nx = space.grid.shape[1]
        self.free = np.asarray(space.traversable, bool)
        n = self.free.size
        src, dst, weight = grid_edges(self.free, space.grid.resolution, cost)
        self.edges = coo_matrix((weight, (src, dst)), shape=(n, n)).tocsr()

    def cells(self, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
        """Cells (n, 2) as (iy, ix) from start to goal, both included; NoPathError if none."""
        ny = self.free.shape[0]
        inside = all(0 <= c[0] < ny and 0 <= c[1] < self.nx for c in (start, goal))
        if not inside or not (self.free[tuple(start)] and self.free[tuple(goal)]):
            raise NoPathError(f"start {start} or goal {goal} is not a traversable cell")
        s, g = int(start[0]) * self.nx + int(start[1]), int(goal[0]) * self.nx + int(goal[1])
        distances, previous = dijkstra(self.edges, directed=False, indices=s, return_predecessors=True)
        if not np.isfinite(distances[g]):
            raise NoPathError(f"no traversable path from {start} to {goal}")
        path = [g]
        while path[-1] != s:
            path.append(int(previous[path[-1]]))
        return np.array([divmod(c, self.nx) for c in reversed(path)], dtype=int).reshape(-1, 2)

    def length(self, cells: np.ndarray) -> float:
        """Length (m) of a cell path (n, 2)."""
        steps = np.diff(np.asarray(cells, float), axis=0)
        return float(np.hypot(steps[:, 0], steps[:, 1]).sum() * self.space.grid.resolution)
