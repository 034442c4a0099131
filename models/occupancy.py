"""A 2-D floor occupancy grid, the map navigation plans on.

Produced by `tasks` from the scene (privileged) and, later, by the perception map. The one home of
the cell arithmetic (world xy <-> (iy, ix), cell centres, per-cell lookups): navigation and tasks
call these methods.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.compiled import kernel


def _cell_index(coordinate, origin, resolution):
    """floor((coordinate - origin) / resolution): the cell along one axis (a float; numpy arrays or
    scalars). Written once: `OccupancyGrid.to_cell` calls it, compiled kernels `cell_index`."""
    return np.floor((coordinate - origin) / resolution)


#: _cell_index compiled (inlined) for numba kernels that walk a grid (navigation, the VBGS floor map)
cell_index = kernel(inline="always")(_cell_index)


class GridError(ValueError):
    """A malformed occupancy grid or a query outside it."""


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """Boolean floor map, not inflated (navigation inflates by the robot's footprint).

    origin: (x0, y0) world coordinates in metres of the corner of cell [0, 0];
    resolution: metres per cell; occupied: bool array (ny, nx), indexed occupied[iy, ix].
    """

    origin: tuple[float, float]
    resolution: float
    occupied: np.ndarray

    def __post_init__(self) -> None:
        occupied = np.asarray(self.occupied)
        if occupied.ndim != 2 or occupied.dtype != bool:
            raise GridError(f"occupied must be a 2-D bool array, got {occupied.dtype} {occupied.shape}")
        if not self.resolution > 0:
            raise GridError(f"resolution must be positive, got {self.resolution}")
        occupied = occupied.copy()
        occupied.setflags(write=False)
        object.__setattr__(self, "occupied", occupied)
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    def to_cell(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) -> integer cells (..., 2) as (iy, ix)."""
        xy = np.asarray(xy, dtype=float)
        ix = _cell_index(xy[..., 0], self.origin[0], self.resolution).astype(int)
        iy = _cell_index(xy[..., 1], self.origin[1], self.resolution).astype(int)
        return np.stack([iy, ix], axis=-1)

    def to_world(self, cells: np.ndarray) -> np.ndarray:
        """Cells (..., 2) as (iy, ix) -> world coordinates (..., 2) of the cell centres."""
        cells = np.asarray(cells)
        x = self.origin[0] + (cells[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (cells[..., 0] + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def centres(self) -> np.ndarray:
        """World coordinates (ny, nx, 2) of every cell centre: centres()[iy, ix] == to_world((iy, ix))."""
        return self.to_world(np.stack(np.indices(self.shape), axis=-1))

    def contains(self, cells: np.ndarray) -> np.ndarray:
        """Whether cells (..., 2) lie inside the grid."""
        cells = np.asarray(cells)
        ny, nx = self.shape
        return (cells[..., 0] >= 0) & (cells[..., 0] < ny) & (cells[..., 1] >= 0) & (cells[..., 1] < nx)

    def lookup(self, values: np.ndarray, xy: np.ndarray, outside) -> np.ndarray:
        """values[to_cell(xy)] for a per-cell array (ny, nx) at world points (..., 2); `outside` where a
        point falls off the grid."""
        cells = self.to_cell(xy)
        inside = self.contains(cells)
        iy = np.clip(cells[..., 0], 0, self.shape[0] - 1)
        ix = np.clip(cells[..., 1], 0, self.shape[1] - 1)
        return np.where(inside, values[iy, ix], outside)

    def is_free(self, xy: np.ndarray) -> np.ndarray:
        """Whether world points (..., 2) fall on free cells inside the grid (outside counts as occupied)."""
        return self.lookup(~self.occupied, xy, False)
