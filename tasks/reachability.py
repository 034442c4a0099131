"""Where a round robot base can drive on a floor grid, and breadth-first paths there.

The footprint inflation and every grid lookup are models.navigation.FreeSpace's (the agent's
navigation plans on the same cells): a cell is traversable when its centre lies farther than the
footprint radius plus one cell from every occupied cell centre. Breadth-first paths run networkx's
BFS on the same 8-connected grid graph the agent's A* searches (models.navigation.grid_graph).
"""
from __future__ import annotations

import networkx as nx
import numpy as np
from scipy import ndimage

from models.navigation import FOOTPRINT, FreeSpace, grid_graph
from models.occupancy import OccupancyGrid

REACH = 0.8                # free floor within this distance of a point counts as its region

__all__ = ["FOOTPRINT", "REACH", "Reachability", "bfs", "path_to"]


class Reachability(FreeSpace):
    """FreeSpace (clearance, traversable, main component, lookups) plus the distance from any cell to
    the nearest `main` cell and the traversable region around a point."""

    def __init__(self, grid: OccupancyGrid, footprint: float = FOOTPRINT) -> None:
        super().__init__(grid, footprint)
        self._to_main = ndimage.distance_transform_edt(~self.main) * grid.resolution if self.main.any() \
            else np.full(self.main.shape, np.inf)

    def cells(self, mask: np.ndarray) -> np.ndarray:
        return np.argwhere(mask)

    def reach_distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance (...,) from points (..., 2) to the nearest main-component cell centre (approximate
        within half a cell); inf outside the grid."""
        return self.lookup(self._to_main, xy, np.inf)

    def region(self, xy: np.ndarray, reach: float = REACH) -> np.ndarray:
        """Mask of traversable cells whose centres lie within `reach` of the point xy (2,)."""
        centres = self.grid.centres()
        near = (centres[..., 0] - xy[0]) ** 2 + (centres[..., 1] - xy[1]) ** 2 <= reach ** 2
        return near & self.traversable


def bfs(traversable: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Breadth-first parents over 8-connected traversable cells from start (iy, ix): an int array
    (ny, nx) of flat parent indices, -1 where unreached, the start its own parent."""
    ny, nx_ = traversable.shape
    parent = np.full(ny * nx_, -1, dtype=np.int64)
    if not traversable[start]:
        return parent.reshape(ny, nx_)
    first = start[0] * nx_ + start[1]
    parent[first] = first
    for child, par in nx.bfs_predecessors(grid_graph(np.asarray(traversable, bool)), first):
        parent[child] = par
    return parent.reshape(ny, nx_)


def path_to(parent: np.ndarray, goal: tuple[int, int]) -> list[tuple[int, int]]:
    """Cells (iy, ix) from the BFS start to goal, [] if goal was not reached."""
    nx_ = parent.shape[1]
    flat = parent.ravel()
    cell = goal[0] * nx_ + goal[1]
    if flat[cell] < 0:
        return []
    path = [cell]
    while flat[cell] != cell:
        cell = int(flat[cell])
        path.append(cell)
    return [divmod(c, nx_) for c in reversed(path)]
