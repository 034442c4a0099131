"""Exact k nearest centres of many query points, one candidate list per small cell of queries (numba).

Neighbouring queries (a camera frame's points) share most of their nearest centres (the map's
means). The queries are bucketed into cubic cells of side `cell`; per cell, with c the centre of
its queries' bounding box and s the largest distance from c to one of them, every query p's k
nearest centres lie within kth(c) + 2 s of c (kth(p) <= kth(c) + |p - c| and |m - c| <= |m - p| +
|p - c|). Those centres are gathered once per cell from a grid over the centres: in growing
Chebyshev rings of cells (as fg_engine.exponential.nearest: ring r and beyond is at least (r - 1) h
away), or, when the previous cell's kth bounds this one's (kth(c) <= kth(c') + |c - c'|), in the
box of cells within that reach. Each query of the cell is compared with those only, nearest to c
first, stopping once |m - c| - |p - c| exceeds its (k + 1)-th best distance.

The answer is the exact k nearest, nearest first (squared distances summed x, y, z in that order,
as scipy's cKDTree does). A row whose k + 1 nearest distances hold an exact tie is flagged in
`tied`: its order (or its k-th member) is not unique, and a caller that must agree with another
search redoes those rows with it. Every bound carries a slack `tol` far above round-off.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper, kernel
from fg_engine.exponential.nearest import centre_grid


@kernel(inline="always")
def _squared(a0, a1, a2, b0, b1, b2):
    """|a - b|^2, summed x, y, z in that order (as cKDTree, so that its distances are matched bit for bit)."""
    d0, d1, d2 = a0 - b0, a1 - b1, a2 - b2
    return d0 * d0 + d1 * d1 + d2 * d2


@kernel(inline="always")
def _insert(best, index, found, size, d, c):
    """Insert distance d of centre c into the sorted (best, index) of `found` entries, at most `size`."""
    slot = min(found, size - 1)
    while slot > 0 and best[slot - 1] > d:
        best[slot] = best[slot - 1]
        index[slot] = index[slot - 1]
        slot -= 1
    best[slot] = d
    index[slot] = c
    return min(found + 1, size)


@helper
def _gather(centres, q, spread, bound, k, grid, cand, cand_d, cand_xyz, top, top_i):
    """The centres within kth(q) + 2 spread of q (3,) into cand / cand_d (their distances to q), sorted
    nearest first (their positions into cand_xyz); returns (how many, kth(q)). bound: an upper bound of kth(q) (inf when none is known:
    the rings are searched). grid: (origin (3,), h, dims (3,), cell_start, order, tol)."""
    origin, h, dims, cell_start, order, tol = grid
    nx, ny, nz = dims[0], dims[1], dims[2]
    found = 0
    count = 0
    reach = bound + 2.0 * spread + tol
    rings = not np.isfinite(reach)
    cx = min(max(int((q[0] - origin[0]) / h), 0), nx - 1)
    cy = min(max(int((q[1] - origin[1]) / h), 0), ny - 1)
    cz = min(max(int((q[2] - origin[2]) / h), 0), nz - 1)
    box = np.zeros(6, dtype=np.int64)
    if not rings:
        for axis in range(3):
            box[axis] = min(max(int(np.floor((q[axis] - reach - origin[axis]) / h)), 0), dims[axis] - 1)
            box[axis + 3] = min(max(int(np.floor((q[axis] + reach - origin[axis]) / h)), 0), dims[axis] - 1)
    last = max(nx, ny, nz) if rings else 0
    for r in range(last + 1):
        if rings:
            if (r - 1) * h > reach:                          # every cell of ring r or beyond is beyond reach
                break
            x0, x1, y0, y1 = max(cx - r, 0), min(cx + r, nx - 1), max(cy - r, 0), min(cy + r, ny - 1)
        else:
            x0, x1, y0, y1 = box[0], box[3], box[1], box[4]
        for x in range(x0, x1 + 1):
            gx = max(origin[0] + x * h - q[0], q[0] - origin[0] - (x + 1) * h, 0.0)
            for y in range(y0, y1 + 1):
                gy = max(origin[1] + y * h - q[1], q[1] - origin[1] - (y + 1) * h, 0.0)
                if rings:
                    side = abs(x - cx) == r or abs(y - cy) == r
                    z0, z1, step = cz - r, cz + r, 1 if side else max(2 * r, 1)   # else only z = cz +- r
                else:
                    z0, z1, step = box[2], box[5], 1
                for z in range(z0, z1 + 1, step):
                    if z < 0 or z >= nz:
                        continue
                    gz = max(origin[2] + z * h - q[2], q[2] - origin[2] - (z + 1) * h, 0.0)
                    if gx * gx + gy * gy + gz * gz > reach * reach:
                        continue
                    cell = (x * ny + y) * nz + z
                    for a in range(cell_start[cell], cell_start[cell + 1]):
                        c = order[a]
                        d = np.sqrt(_squared(centres[c, 0], centres[c, 1], centres[c, 2], q[0], q[1], q[2]))
                        if d > reach:
                            continue
                        cand[count] = c
                        cand_d[count] = d
                        count += 1
                        if found < k or d < top[k - 1]:
                            found = _insert(top, top_i, found, k, d, c)
                            if found == k:
                                reach = min(reach, top[k - 1] + 2.0 * spread + tol)
    kept = 0
    for a in range(count):                                   # the ones within the final reach, sorted
        if cand_d[a] <= reach:
            kept = _insert(cand_d, cand, kept, kept + 1, cand_d[a], cand[a])
    for a in range(kept):
        cand_xyz[a, 0], cand_xyz[a, 1], cand_xyz[a, 2] = centres[cand[a], 0], centres[cand[a], 1], centres[cand[a], 2]
    return kept, top[k - 1]


@helper
def _runs(queries, cell):
    """Queries grouped by cubic cell of side `cell`: (order (n,), run starts (runs + 1,))."""
    n = queries.shape[0]
    low = np.empty(3)
    for axis in range(3):
        low[axis] = queries[:, axis].min()
    keys = np.empty((n, 3), dtype=np.int64)
    span = np.zeros(3, dtype=np.int64)
    for i in range(n):
        for axis in range(3):
            keys[i, axis] = int((queries[i, axis] - low[axis]) / cell)
            span[axis] = max(span[axis], keys[i, axis] + 1)
    key = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    order = np.argsort(key)
    starts = np.empty(n + 1, dtype=np.int64)
    runs = 0
    for a in range(n):
        if a == 0 or key[order[a]] != key[order[a - 1]]:
            starts[runs] = a
            runs += 1
    starts[runs] = n
    return order, starts[:runs + 1]


@kernel
def _cell_k_nearest(centres, queries, k, cell, grid, out, tied):
    m = centres.shape[0]
    tol = grid[5]
    order, starts = _runs(queries, cell)
    cand, cand_d, cand_xyz = np.empty(m, dtype=np.int64), np.empty(m), np.empty((m, 3))
    top, top_i = np.empty(k), np.empty(k, dtype=np.int64)
    size = min(k + 1, m)
    best, best_i = np.empty(size), np.empty(size, dtype=np.int64)
    q, previous = np.empty(3), np.empty(3)
    previous_kth = np.inf
    for run in range(starts.shape[0] - 1):
        first, last = starts[run], starts[run + 1]
        for axis in range(3):
            lo, hi = np.inf, -np.inf
            for a in range(first, last):
                lo, hi = min(lo, queries[order[a], axis]), max(hi, queries[order[a], axis])
            q[axis] = 0.5 * (lo + hi)
        spread = 0.0
        for a in range(first, last):
            i = order[a]
            spread = max(spread, np.sqrt(_squared(queries[i, 0], queries[i, 1], queries[i, 2], q[0], q[1], q[2])))
        # kth(q) <= kth(previous centre) + their distance; a far jump searches the rings instead
        step = np.sqrt(_squared(q[0], q[1], q[2], previous[0], previous[1], previous[2]))
        bound = previous_kth + step if step <= previous_kth else np.inf
        kept, previous_kth = _gather(centres, q, spread, bound, k, grid, cand, cand_d, cand_xyz, top, top_i)
        previous[:] = q
        for a in range(first, last):
            i = order[a]
            found = _nearest(queries[i], q, tol, cand, cand_d, cand_xyz, kept, size, best, best_i)
            for j in range(k):
                out[i, j] = best_i[j]
            for j in range(found - 1):
                if best[j] == best[j + 1]:
                    tied[i] = True


@kernel(inline="always")
def _nearest(p, q, tol, cand, cand_d, cand_xyz, kept, size, best, best_i):
    """The `size` nearest to p (3,) of the `kept` candidates (sorted by their distance cand_d to q) into
    the sorted (best, best_i) (squared distances, centre indices); returns how many were found."""
    p0, p1, p2 = p[0], p[1], p[2]
    offset = np.sqrt(_squared(p0, p1, p2, q[0], q[1], q[2])) + tol
    n = min(size, kept)
    for b in range(n):                                       # the first ones fill the list
        _insert(best, best_i, b, size, _squared(cand_xyz[b, 0], cand_xyz[b, 1], cand_xyz[b, 2], p0, p1, p2), cand[b])
    if n < size:
        return n
    worst = best[size - 1]
    stop = np.sqrt(worst) + offset                           # candidates farther from q than this cannot enter
    for b in range(n, kept):
        if cand_d[b] > stop:
            break
        d = _squared(cand_xyz[b, 0], cand_xyz[b, 1], cand_xyz[b, 2], p0, p1, p2)
        if d < worst:
            _insert(best, best_i, size, size, d, cand[b])
            worst = best[size - 1]
            stop = np.sqrt(worst) + offset
    return size


def cell_k_nearest(centres: np.ndarray, queries: np.ndarray, k: int, cell: float = 0.3,
                   fineness: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Indices (n, k) into centres (m, 3) of each query's (n, 3) k nearest (nearest first), m >= k >= 1,
    and tied (n,) bool: rows with an exact tie among their k + 1 nearest distances. `cell` (m): the
    side of the query cells that share a candidate list; `fineness`: centre-grid cells per mean spacing."""
    centres = np.ascontiguousarray(centres, dtype=float)
    queries = np.ascontiguousarray(queries, dtype=float)
    out = np.empty((len(queries), k), dtype=np.int64)
    tied = np.zeros(len(queries), dtype=bool)
    if len(queries) == 0:
        return out, tied
    low, h, dims, cell_start, order = centre_grid(centres, fineness)
    extent = np.maximum(centres.max(axis=0) - low, 1e-6)
    tol = 1e-9 * (1.0 + max(float(np.abs(centres).max()), float(np.abs(queries).max()), float(extent.max())))
    _cell_k_nearest(centres, queries, int(k), float(cell), (low, h, dims, cell_start, order, tol), out, tied)
    return out, tied
