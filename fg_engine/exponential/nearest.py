"""Exact k nearest neighbours of many query points among few centres, on a uniform grid (numba).

The centres are bucketed into cubic cells of side h (about one centre per cell of their bounding
box); each query visits the cells around its own in growing Chebyshev rings and stops once every
unvisited cell is farther than its k-th best distance (a cell in ring r + 1 is at least r h away).
Same answer as a KD-tree query, a few times faster for one frame of points (one thread).
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel


@kernel
def _k_nearest(centres, queries, k, origin, h, dims, cell_start, order):
    n = queries.shape[0]
    out = np.full((n, k), -1, dtype=np.int64)
    best = np.empty(k)
    nx, ny, nz = dims[0], dims[1], dims[2]
    limit = max(nx, ny, nz)
    for i in range(n):
        q0, q1, q2 = queries[i, 0], queries[i, 1], queries[i, 2]
        cx = min(max(int((q0 - origin[0]) / h), 0), nx - 1)
        cy = min(max(int((q1 - origin[1]) / h), 0), ny - 1)
        cz = min(max(int((q2 - origin[2]) / h), 0), nz - 1)
        found = 0
        for j in range(k):
            best[j] = np.inf
        for r in range(limit + 1):
            for x in range(max(cx - r, 0), min(cx + r, nx - 1) + 1):
                for y in range(max(cy - r, 0), min(cy + r, ny - 1) + 1):
                    side = abs(x - cx) == r or abs(y - cy) == r
                    step = 1 if side else 2 * r          # inside the shell's x-y span only z = cz +- r
                    for z in range(cz - r, cz + r + 1, max(step, 1)):
                        if z < 0 or z >= nz:
                            continue
                        cell = (x * ny + y) * nz + z
                        for a in range(cell_start[cell], cell_start[cell + 1]):
                            c = order[a]
                            d = (centres[c, 0] - q0) ** 2 + (centres[c, 1] - q1) ** 2 + (centres[c, 2] - q2) ** 2
                            if found < k or d < best[k - 1]:
                                slot = min(found, k - 1)
                                while slot > 0 and best[slot - 1] > d:
                                    best[slot] = best[slot - 1]
                                    out[i, slot] = out[i, slot - 1]
                                    slot -= 1
                                best[slot] = d
                                out[i, slot] = c
                                found = min(found + 1, k)
            # every cell of ring r + 1 or beyond is at least r h from the query (clamped or not)
            if found == k and best[k - 1] <= (r * h) ** 2:
                break
    return out


def centre_grid(centres: np.ndarray, fineness: float = 1.0):
    """The centres (m, 3) bucketed into cubic cells of side h (about `fineness` cells per mean
    spacing over their bounding box): (origin (3,), h, dims (3,), cell_start (cells + 1,), order (m,)),
    the centres of cell c being order[cell_start[c]:cell_start[c + 1]], cell c = (x ny + y) nz + z."""
    low, high = centres.min(axis=0), centres.max(axis=0)
    extent = np.maximum(high - low, 1e-6)
    h = max(float(np.prod(extent) / len(centres)) ** (1 / 3) / fineness, float(extent.max()) / 256, 1e-6)
    dims = np.maximum(np.ceil(extent / h).astype(np.int64), 1)
    cells = np.minimum(((centres - low) / h).astype(np.int64), dims - 1)
    flat = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    order = np.argsort(flat, kind="stable")
    cell_start = np.searchsorted(flat[order], np.arange(int(np.prod(dims)) + 1))
    return low, h, dims, cell_start, order


def k_nearest(centres: np.ndarray, queries: np.ndarray, k: int) -> np.ndarray:
    """Indices (n, k) into centres (m, 3) of each query's k nearest (nearest first); m >= k >= 1."""
    centres = np.ascontiguousarray(centres, dtype=float)
    queries = np.ascontiguousarray(queries, dtype=float)
    return _k_nearest(centres, queries, int(k), *centre_grid(centres))


@kernel
def within_reach(centres, queries, reach):
    """Bool (n,): whether some centre (m, 3), sorted by x, lies closer than `reach` to each query
    (n, 3): |c - q|^2 < reach^2, squares summed x, y, z; only the centres within reach in x (and a
    round-off margin) are tried."""
    n, m = queries.shape[0], centres.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    limit = reach * reach
    window = reach * (1.0 + 1e-9) + 1e-12
    xs = centres[:, 0].copy()
    for i in range(n):
        q0, q1, q2 = queries[i, 0], queries[i, 1], queries[i, 2]
        for a in range(np.searchsorted(xs, q0 - window), m):
            if xs[a] > q0 + window:
                break
            d0, d1, d2 = centres[a, 0] - q0, centres[a, 1] - q1, centres[a, 2] - q2
            if d0 * d0 + d1 * d1 + d2 * d2 < limit:
                out[i] = True
                break
    return out
