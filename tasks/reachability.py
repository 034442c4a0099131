"""Where a round robot base can drive on a floor grid, and breadth-first paths there.

A cell is traversable when its centre lies farther than the footprint radius plus one cell from
every occupied cell centre (the extra cell covers the rasterisation); 8-connected moves.
"""
from __future__ import annotations

from collections import deque

import numpy as np
from scipy import ndimage

from models.occupancy import OccupancyGrid

FOOTPRINT = 0.30
REACH = 0.8                # free floor within this distance of a point counts as its region
_MOVES = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


class Reachability:
    """Traversable cells of `grid` for a base of radius `footprint`, their largest connected
    component (`main`), the distance from any cell to the nearest `main` cell, and `clearance`
    (ny, nx): the distance (m) from each cell centre to the nearest occupied cell centre."""

    def __init__(self, grid: OccupancyGrid, footprint: float = FOOTPRINT) -> None:
        self.grid = grid
        res = grid.resolution
        padded = np.pad(~grid.occupied, 1, constant_values=False)      # outside the grid is a wall
        clearance = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * res
        self.clearance = clearance
        self.traversable = clearance > footprint + res
        labels, count = ndimage.label(self.traversable, structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        sizes[0] = 0
        self.main = labels == int(np.argmax(sizes)) if count else np.zeros_like(self.traversable)
        self._to_main = ndimage.distance_transform_edt(~self.main) * res if self.main.any() \
            else np.full(self.main.shape, np.inf)

    def cells(self, mask: np.ndarray) -> np.ndarray:
        return np.argwhere(mask)

    def reach_distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance (...,) from points (..., 2) to the nearest main-component cell centre (approximate
        within half a cell); inf outside the grid."""
        xy = np.asarray(xy, float)
        cells = self.grid.to_cell(xy)
        inside = self.grid.contains(cells)
        iy = np.clip(cells[..., 0], 0, self.grid.shape[0] - 1)
        ix = np.clip(cells[..., 1], 0, self.grid.shape[1] - 1)
        return np.where(inside, self._to_main[iy, ix], np.inf)

    def clearance_at(self, xy: np.ndarray) -> np.ndarray:
        """Clearance (...,) at world points (..., 2); 0 outside the grid."""
        cells = self.grid.to_cell(np.asarray(xy, float))
        inside = self.grid.contains(cells)
        iy = np.clip(cells[..., 0], 0, self.grid.shape[0] - 1)
        ix = np.clip(cells[..., 1], 0, self.grid.shape[1] - 1)
        return np.where(inside, self.clearance[iy, ix], 0.0)

    def region(self, xy: np.ndarray, reach: float = REACH) -> np.ndarray:
        """Mask of traversable cells whose centres lie within `reach` of the point xy (2,)."""
        ny, nx = self.grid.shape
        centres_x = self.grid.origin[0] + (np.arange(nx) + 0.5) * self.grid.resolution
        centres_y = self.grid.origin[1] + (np.arange(ny) + 0.5) * self.grid.resolution
        near = (centres_x[None, :] - xy[0]) ** 2 + (centres_y[:, None] - xy[1]) ** 2 <= reach ** 2
        return near & self.traversable


def bfs(traversable: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Breadth-first parents over 8-connected traversable cells from start (iy, ix): an int array
    (ny, nx) of flat parent indices, -1 where unreached, the start its own parent."""
    ny, nx = traversable.shape
    parent = np.full(ny * nx, -1, dtype=np.int64)
    if not traversable[start]:
        return parent.reshape(ny, nx)
    flat_free = traversable.ravel()
    first = start[0] * nx + start[1]
    parent[first] = first
    queue = deque([first])
    while queue:
        cell = queue.popleft()
        iy, ix = divmod(cell, nx)
        for dy, dx in _MOVES:
            y, x = iy + dy, ix + dx
            if 0 <= y < ny and 0 <= x < nx:
                neighbour = y * nx + x
                if parent[neighbour] < 0 and flat_free[neighbour]:
                    parent[neighbour] = cell
                    queue.append(neighbour)
    return parent.reshape(ny, nx)


def path_to(parent: np.ndarray, goal: tuple[int, int]) -> list[tuple[int, int]]:
    """Cells (iy, ix) from the BFS start to goal, [] if goal was not reached."""
    nx = parent.shape[1]
    flat = parent.ravel()
    cell = goal[0] * nx + goal[1]
    if flat[cell] < 0:
        return []
    path = [cell]
    while flat[cell] != cell:
        cell = int(flat[cell])
        path.append(cell)
    return [divmod(c, nx) for c in reversed(path)]
