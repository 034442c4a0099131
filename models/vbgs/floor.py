"""The map projected onto the floor: a 2-D OccupancyGrid for navigation.

A cell is occupied when its centre (x, y) lies under some component's `factor`-sigma ellipsoid
within the height band [low, high]: with d = (x, y) - m_xy, the ellipsoid's slice at (x, y) is
z in z_c +- h, z_c = m_z + S_zxy S_xy^-1 d, h = sqrt((factor^2 - d^T S_xy^-1 d) (S_zz - S_zxy S_xy^-1 S_xyz)),
and the cell is occupied if that interval meets the band. A component whose ellipsoid meets the
band but covers no cell centre marks the cell under its mean. Only components that absorbed at
least `min_count` points count (a few stray points are not an obstacle).
"""
from __future__ import annotations

import numba
import numpy as np

from fg_engine.exponential import PlugInMixture
from models.occupancy import GridError, OccupancyGrid


@numba.njit(cache=True)
def _rasterise(means, covariances, factor, low, high, x0, y0, resolution, occupied):
    ny, nx = occupied.shape
    limit = factor * factor
    for k in range(means.shape[0]):
        sxx, sxy, syy = covariances[k, 0, 0], covariances[k, 0, 1], covariances[k, 1, 1]
        det = sxx * syy - sxy * sxy
        ixx, ixy, iyy = syy / det, -sxy / det, sxx / det
        # regression of z on (x, y) and the conditional variance
        gx = ixx * covariances[k, 2, 0] + ixy * covariances[k, 2, 1]
        gy = ixy * covariances[k, 2, 0] + iyy * covariances[k, 2, 1]
        conditional = covariances[k, 2, 2] - (gx * covariances[k, 0, 2] + gy * covariances[k, 1, 2])
        lo_x = int(np.floor((means[k, 0] - factor * np.sqrt(sxx) - x0) / resolution))
        hi_x = int(np.floor((means[k, 0] + factor * np.sqrt(sxx) - x0) / resolution))
        lo_y = int(np.floor((means[k, 1] - factor * np.sqrt(syy) - y0) / resolution))
        hi_y = int(np.floor((means[k, 1] + factor * np.sqrt(syy) - y0) / resolution))
        covered = False
        for iy in range(max(lo_y, 0), min(hi_y, ny - 1) + 1):
            for ix in range(max(lo_x, 0), min(hi_x, nx - 1) + 1):
                dx = x0 + (ix + 0.5) * resolution - means[k, 0]
                dy = y0 + (iy + 0.5) * resolution - means[k, 1]
                d2 = ixx * dx * dx + 2.0 * ixy * dx * dy + iyy * dy * dy
                if d2 > limit:
                    continue
                covered = True
                centre = means[k, 2] + gx * dx + gy * dy
                half = np.sqrt((limit - d2) * max(conditional, 0.0))
                if centre - half <= high and centre + half >= low:
                    occupied[iy, ix] = True
        if not covered:
            half = factor * np.sqrt(covariances[k, 2, 2])
            ix = int(np.floor((means[k, 0] - x0) / resolution))
            iy = int(np.floor((means[k, 1] - y0) / resolution))
            if 0 <= ix < nx and 0 <= iy < ny and means[k, 2] - half <= high and means[k, 2] + half >= low:
                occupied[iy, ix] = True


def floor_grid(mixture: PlugInMixture, origin: tuple[float, float], shape: tuple[int, int], resolution: float = 0.05,
               band: tuple[float, float] = (0.05, 1.5), factor: float = 2.0, min_count: float = 5.0) -> OccupancyGrid:
    """The occupancy grid (ny, nx) = `shape` with corner `origin` (x0, y0) and cells of `resolution` m."""
    if not (factor > 0 and resolution > 0 and band[1] > band[0]):
        raise GridError(f"floor_grid needs factor > 0, resolution > 0 and band low < high, got {factor}, "
                        f"{resolution}, {band}")
    keep = mixture.counts >= min_count
    occupied = np.zeros(tuple(int(n) for n in shape), dtype=bool)
    _rasterise(np.ascontiguousarray(mixture.means[keep]), np.ascontiguousarray(mixture.covariances[keep]),
               float(factor), float(band[0]), float(band[1]), float(origin[0]), float(origin[1]), float(resolution),
               occupied)
    return OccupancyGrid(origin, resolution, occupied)


def like(grid: OccupancyGrid, mixture: PlugInMixture, **options) -> OccupancyGrid:
    """The map's grid on the same cells as `grid` (e.g. the privileged floor grid, to compare)."""
    return floor_grid(mixture, grid.origin, grid.shape, grid.resolution, **options)
