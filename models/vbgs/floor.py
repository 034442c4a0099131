"""The map projected onto the floor: a 2-D OccupancyGrid for navigation.

A cell is occupied when some component's `factor`-sigma ellipsoid {p : (p - m)^T S^-1 (p - m) <=
factor^2} meets the cell's column within the height band, the box [cell] x [low, high]: the
minimum of the convex quadratic over that box is found exactly (every face, edge and corner of the
box and its inside: the unconstrained minimiser on each, kept when it lies on that piece) and
compared with factor^2. Only components that absorbed at least `min_count` points count (a few
stray points are not an obstacle).
"""
from __future__ import annotations

import numba
import numpy as np

from fg_engine.exponential import PlugInMixture
from models.occupancy import GridError, OccupancyGrid


@numba.njit(cache=True)
def box_minimum(mean, precision, lo, hi):
    """min over the box lo <= p <= hi (3,) of (p - mean)^T precision (p - mean)."""
    best = np.inf
    p = np.empty(3)
    for state in range(27):                       # per coordinate: 0 free, 1 at lo, 2 at hi
        code = state
        free = np.zeros(3, dtype=np.bool_)
        for i in range(3):
            s = code % 3
            code //= 3
            free[i] = s == 0
            p[i] = lo[i] if s == 1 else hi[i]
        n_free = free.sum()
        if n_free > 0:
            index = np.flatnonzero(free)
            a = np.empty((n_free, n_free))
            b = np.empty(n_free)
            for r in range(n_free):
                b[r] = 0.0
                for j in range(3):
                    if not free[j]:
                        b[r] -= precision[index[r], j] * (p[j] - mean[j])
                for c in range(n_free):
                    a[r, c] = precision[index[r], index[c]]
            offset = np.linalg.solve(a, b)
            inside = True
            for r in range(n_free):
                value = mean[index[r]] + offset[r]
                if value < lo[index[r]] or value > hi[index[r]]:
                    inside = False
                p[index[r]] = value
            if not inside:
                continue
        d = p - mean
        q = d @ precision @ d
        if q < best:
            best = q
    return best


@numba.njit(cache=True)
def _rasterise(means, covariances, factor, low, high, x0, y0, resolution, occupied):
    ny, nx = occupied.shape
    limit = factor * factor
    lo, hi = np.empty(3), np.empty(3)
    lo[2], hi[2] = low, high
    for k in range(means.shape[0]):
        reach = factor * np.sqrt(np.diag(covariances[k]))
        if means[k, 2] - reach[2] > high or means[k, 2] + reach[2] < low:
            continue
        precision = np.linalg.inv(covariances[k])
        ix0 = max(int(np.floor((means[k, 0] - reach[0] - x0) / resolution)), 0)
        ix1 = min(int(np.floor((means[k, 0] + reach[0] - x0) / resolution)), nx - 1)
        iy0 = max(int(np.floor((means[k, 1] - reach[1] - y0) / resolution)), 0)
        iy1 = min(int(np.floor((means[k, 1] + reach[1] - y0) / resolution)), ny - 1)
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                if occupied[iy, ix]:
                    continue
                lo[0], hi[0] = x0 + ix * resolution, x0 + (ix + 1) * resolution
                lo[1], hi[1] = y0 + iy * resolution, y0 + (iy + 1) * resolution
                if box_minimum(means[k], precision, lo, hi) <= limit:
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

