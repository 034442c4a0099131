"""The map projected onto the floor: a 2-D OccupancyGrid for navigation.

A cell is occupied when some component's `factor`-sigma ellipsoid {p : (p - m)^T S^-1 (p - m) <=
factor^2} meets the cell's column within the height band, the box [cell] x [low, high]: the
minimum of the convex quadratic over that box is found exactly (every face, edge and corner of the
box and its inside: the unconstrained minimiser on each, kept when it lies on that piece) and
compared with factor^2. Only components that absorbed at least `min_count` points count (a few
stray points are not an obstacle).

The kernels allocate nothing per cell (the pieces are solved in closed form: 1 x 1 and 2 x 2
systems) and stop at the first piece whose value is within the limit, after trying the box's point
nearest the mean coordinate-wise: about 2 ms for the agent's 2,500 components, against 35 ms for
the former per-piece `np.linalg.solve` (same cells).
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel
from fg_engine.exponential import PlugInMixture
from models.occupancy import GridError, OccupancyGrid, cell_index


@kernel(inline="always")
def _quadratic(precision, d0, d1, d2):
    """d^T precision d, as (d @ precision) @ d."""
    v0 = d0 * precision[0, 0] + d1 * precision[1, 0] + d2 * precision[2, 0]
    v1 = d0 * precision[0, 1] + d1 * precision[1, 1] + d2 * precision[2, 1]
    v2 = d0 * precision[0, 2] + d1 * precision[1, 2] + d2 * precision[2, 2]
    return v0 * d0 + v1 * d1 + v2 * d2


@kernel
def _box_minimum(mean, precision, lo, hi, stop):
    """min over the box lo <= p <= hi (3,) of (p - mean)^T precision (p - mean); returns early, with
    a value <= stop, as soon as one piece of the box reaches `stop` (stop = -inf: the exact minimum)."""
    inside = True
    for i in range(3):
        if mean[i] < lo[i] or mean[i] > hi[i]:
            inside = False
    if inside:
        return 0.0
    p = np.empty(3)
    for i in range(3):                            # the box's point nearest the mean, axis by axis
        p[i] = min(max(mean[i], lo[i]), hi[i])
    best = _quadratic(precision, p[0] - mean[0], p[1] - mean[1], p[2] - mean[2])
    if best <= stop:
        return best
    for state in range(1, 27):                    # per coordinate: 0 free, 1 at lo, 2 at hi
        code, free, n_free = state, 0, 0
        for i in range(3):
            s = code % 3
            code //= 3
            if s == 0:
                free |= 1 << i
                n_free += 1
            p[i] = lo[i] if s == 1 else hi[i]
        if n_free == 1:
            a = 0 if free & 1 else (1 if free & 2 else 2)
            b = 0.0
            for j in range(3):
                if j != a:
                    b -= precision[a, j] * (p[j] - mean[j])
            p[a] = mean[a] + b / precision[a, a]
            if p[a] < lo[a] or p[a] > hi[a]:
                continue
        elif n_free == 2:
            fixed = 0 if not free & 1 else (1 if not free & 2 else 2)
            a = 1 if fixed == 0 else 0
            c = 1 if fixed == 2 else 2
            e = p[fixed] - mean[fixed]
            b0, b1 = -precision[a, fixed] * e, -precision[c, fixed] * e
            p00, p01, p10, p11 = precision[a, a], precision[a, c], precision[c, a], precision[c, c]
            det = p00 * p11 - p01 * p10
            p[a] = mean[a] + (b0 * p11 - p01 * b1) / det
            p[c] = mean[c] + (p00 * b1 - p10 * b0) / det
            if p[a] < lo[a] or p[a] > hi[a] or p[c] < lo[c] or p[c] > hi[c]:
                continue
        value = _quadratic(precision, p[0] - mean[0], p[1] - mean[1], p[2] - mean[2])
        if value < best:
            best = value
            if best <= stop:
                return best
    return best


@kernel
def box_minimum(mean, precision, lo, hi):
    """min over the box lo <= p <= hi (3,) of (p - mean)^T precision (p - mean)."""
    return _box_minimum(mean, precision, lo, hi, -np.inf)


@kernel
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
        ix0 = max(int(cell_index(means[k, 0] - reach[0], x0, resolution)), 0)
        ix1 = min(int(cell_index(means[k, 0] + reach[0], x0, resolution)), nx - 1)
        iy0 = max(int(cell_index(means[k, 1] - reach[1], y0, resolution)), 0)
        iy1 = min(int(cell_index(means[k, 1] + reach[1], y0, resolution)), ny - 1)
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                if occupied[iy, ix]:
                    continue
                lo[0], hi[0] = x0 + ix * resolution, x0 + (ix + 1) * resolution
                lo[1], hi[1] = y0 + iy * resolution, y0 + (iy + 1) * resolution
                if _box_minimum(means[k], precision, lo, hi, limit) <= limit:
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
