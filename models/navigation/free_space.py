"""Where a round robot base fits on a floor grid: the one place for footprint inflation and
free-space queries (cell lookup, nearest free cell, line of sight, the main connected region).

A cell is traversable when its centre lies farther than the footprint radius plus `margin_cells`
cells from every occupied cell centre (the margin covers the rasterisation of the obstacles);
outside the grid counts as a wall. Used by navigation (A*, waypoint thinning) and by the episode
validation in `tasks`.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from fg_engine.compiled import kernel
from models.occupancy import GridError, OccupancyGrid, cell_index

#: the Fetch's footprint radius (m), HAB_REFERENCE.md
FOOTPRINT = 0.30


class FreeSpace:
    """The footprint-inflated grid.

    clearance (ny, nx): distance (m) from each cell centre to the nearest occupied cell centre or
    the grid's outer wall; traversable (ny, nx) bool: clearance > footprint + margin_cells *
    resolution; main (ny, nx) bool: the largest 8-connected traversable component.
    """

    def __init__(self, grid: OccupancyGrid, footprint: float = FOOTPRINT, margin_cells: float = 1.0) -> None:
        if not (np.isfinite(footprint) and footprint >= 0):
            raise GridError(f"footprint radius must be finite and >= 0, got {footprint}")
        self.grid, self.footprint = grid, float(footprint)
        res = grid.resolution
        padded = np.pad(~grid.occupied, 1, constant_values=False)      # outside the grid is a wall
        distances, nearest = ndimage.distance_transform_edt(padded, return_indices=True)
        self.clearance = distances[1:-1, 1:-1] * res
        self.limit = self.footprint + margin_cells * res                # traversable: clearance above it
        self.traversable = self.clearance > self.limit
        self.traversable.setflags(write=False)
        labels, count = ndimage.label(self.traversable, structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        sizes[0] = 0
        self.labels = labels
        self.main = labels == int(np.argmax(sizes)) if count else np.zeros_like(self.traversable)
        # index of the nearest traversable cell of every cell (for nearest_free)
        if self.traversable.any():
            _, self._nearest_free = ndimage.distance_transform_edt(~self.traversable, return_indices=True)
        else:
            self._nearest_free = None
        self.line_of_sight(grid.origin, grid.origin)      # loads its kernel now, not at the first plan

    # --- lookups ---------------------------------------------------------------------------------
    def cell(self, xy: np.ndarray) -> np.ndarray:
        """World points (..., 2) -> cells (..., 2) as (iy, ix), possibly outside the grid."""
        return self.grid.to_cell(xy)

    def lookup(self, values: np.ndarray, xy: np.ndarray, outside) -> np.ndarray:
        """values[cell(xy)] for a per-cell array (ny, nx) at world points (..., 2); `outside` where a
        point falls off the grid (OccupancyGrid.lookup)."""
        return self.grid.lookup(values, xy, outside)

    def is_traversable(self, xy: np.ndarray) -> np.ndarray:
        """Whether the base may stand at world points (..., 2)."""
        return self.lookup(self.traversable, xy, False)

    def clearance_at(self, xy: np.ndarray) -> np.ndarray:
        """Clearance (m) at world points (..., 2); 0 outside the grid."""
        return self.lookup(self.clearance, xy, 0.0)

    def nearest_free_cell(self, xy: np.ndarray) -> tuple[int, int]:
        """The traversable cell (iy, ix) nearest to the world point xy (2,) (the point's own cell
        when it is traversable; a point off the grid is first clamped onto it)."""
        if self._nearest_free is None:
            raise GridError("the grid has no traversable cell for this footprint")
        iy, ix = self.grid.to_cell(np.asarray(xy, float))
        iy = int(np.clip(iy, 0, self.grid.shape[0] - 1))
        ix = int(np.clip(ix, 0, self.grid.shape[1] - 1))
        return int(self._nearest_free[0, iy, ix]), int(self._nearest_free[1, iy, ix])

    def nearest_free(self, xy: np.ndarray) -> np.ndarray:
        """World centre (2,) of `nearest_free_cell(xy)`."""
        return self.grid.to_world(np.array(self.nearest_free_cell(xy)))

    def line_of_sight(self, a: np.ndarray, b: np.ndarray, clearance: float = 0.0) -> bool:
        """Whether the straight segment from world point a (2,) to b (2,) stays on traversable
        cells whose clearance is at least `clearance` m (sampled every quarter cell, both ends
        included; `segment_clear`)."""
        a, b = np.asarray(a, float), np.asarray(b, float)
        return bool(segment_clear(self.clearance, self.grid.origin[0], self.grid.origin[1], self.grid.resolution,
                                  self.limit, a[0], a[1], b[0], b[1], float(clearance)))

    def connected(self, a: tuple[int, int], b: tuple[int, int]) -> bool:
        """Whether cells a and b (iy, ix) are traversable and in the same 8-connected component."""
        la, lb = self.labels[a], self.labels[b]
        return bool(la > 0 and la == lb)


@kernel
def segment_clear(clearance, x0, y0, resolution, limit, ax, ay, bx, by, least):
    """Whether every sample of the segment (ax, ay) -> (bx, by), one every quarter cell with both
    ends (numpy's linspace of the fractions), lies on a cell of `clearance` (ny, nx) above `limit`
    and at least `least` (a point off the grid reads clearance 0: never)."""
    dx, dy = bx - ax, by - ay
    samples = max(2, int(np.ceil(4 * np.sqrt(dx * dx + dy * dy) / resolution)) + 1)
    step = 1.0 / (samples - 1)
    ny, nx = clearance.shape
    for k in range(samples):
        t = 1.0 if k == samples - 1 else k * step
        ix = int(cell_index(ax + t * dx, x0, resolution))
        iy = int(cell_index(ay + t * dy, y0, resolution))
        found = clearance[iy, ix] if 0 <= iy < ny and 0 <= ix < nx else 0.0
        if not (found > limit and found >= least):
            return False
    return True
