"""A* over the traversable cells of a FreeSpace with networkx's `astar_path`.

The grid graph is 8-connected: nodes are flat cell indices iy * nx + ix, edges join traversable
neighbours with their centre distance (1 or sqrt 2 cells, in metres) as weight, optionally times a
per-cell cost >= 1 (the mean of the two ends); the heuristic is the Euclidean distance between cell
centres, which never overestimates, so paths are the cheapest. `clearance_cost` makes cells closer
to obstacles than a comfortable clearance dearer, so routes keep to the middle of passages (the
folded arm reaches past the footprint when the base turns).
The graph is built once per FreeSpace (vectorised edge lists; about a second for a full apartment
grid, see examples/benchmarks/astar_speed.py) and searched per query.
"""
from __future__ import annotations

import math

import networkx as nx
import numpy as np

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


def grid_graph(free: np.ndarray, resolution: float = 1.0, cost: np.ndarray | None = None) -> nx.Graph:
    """Undirected 8-connected graph over the True cells of `free` (ny, nx); node = flat index,
    edge attribute `weight` = centre distance in metres (resolution per cell), times the mean
    `cost` (ny, nx) of its two cells when given."""
    ny, nx_ = free.shape
    graph = nx.Graph()
    graph.add_nodes_from(np.flatnonzero(free).tolist())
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
        graph.add_weighted_edges_from(zip(src.tolist(), dst.tolist(), weight.tolist()))
    return graph


class GridAStar:
    """Cheapest 8-connected paths on `space.traversable` (networkx A*, Euclidean heuristic);
    cost (ny, nx) >= 1 per cell, or None for shortest paths."""

    def __init__(self, space: FreeSpace, cost: np.ndarray | None = None) -> None:
        if cost is not None and (np.shape(cost) != space.grid.shape or not np.all(np.asarray(cost) >= 1.0)):
            raise ValueError(f"A* cell costs need the grid's shape {space.grid.shape} and values >= 1")
        self.space = space
        self.nx = space.grid.shape[1]
        self.graph = grid_graph(np.asarray(space.traversable), space.grid.resolution, cost)
        self.expanded = 0          # heuristic calls of the last search (a proxy for its work)

    def _heuristic(self, a: int, b: int) -> float:
        self.expanded += 1
        ay, ax = divmod(a, self.nx)
        by, bx = divmod(b, self.nx)
        return self.space.grid.resolution * math.hypot(ay - by, ax - bx)

    def cells(self, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
        """Cells (n, 2) as (iy, ix) from start to goal, both included; NoPathError if none."""
        s, g = start[0] * self.nx + start[1], goal[0] * self.nx + goal[1]
        if s not in self.graph or g not in self.graph:
            raise NoPathError(f"start {start} or goal {goal} is not a traversable cell")
        self.expanded = 0
        try:
            path = nx.astar_path(self.graph, s, g, heuristic=self._heuristic, weight="weight")
        except nx.NetworkXNoPath:
            raise NoPathError(f"no traversable path from {start} to {goal}") from None
        return np.array([divmod(c, self.nx) for c in path], dtype=int).reshape(-1, 2)

    def length(self, cells: np.ndarray) -> float:
        """Length (m) of a cell path (n, 2)."""
        steps = np.diff(np.asarray(cells, float), axis=0)
        return float(np.hypot(steps[:, 0], steps[:, 1]).sum() * self.space.grid.resolution)
