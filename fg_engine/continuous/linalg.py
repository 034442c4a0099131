"""Small dense solves without a threaded BLAS.

The controller solves a ~150 x 150 system several times per control tick; a multi-threaded BLAS
on a busy machine makes each solve tens of milliseconds (thread start-up and contention), so the
solve is a compiled LU with partial pivoting (numba), which runs on the calling thread only.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel


@kernel
def _lu_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = a.shape[0]
    a = a.copy()
    x = b.copy()
    for k in range(n):
        pivot = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best, pivot = abs(a[i, k]), i
        if pivot != k:
            for j in range(n):
                a[k, j], a[pivot, j] = a[pivot, j], a[k, j]
            x[k], x[pivot] = x[pivot], x[k]
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            factor = a[i, k] * inv
            if factor != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= factor * a[k, j]
                x[i] -= factor * x[k]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= a[i, j] * x[j]
        x[i] = s / a[i, i]
    return x


def solve(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """x with matrix x = rhs, matrix (n, n) non-singular, rhs (n,)."""
    return _lu_solve(np.ascontiguousarray(matrix, dtype=np.float64), np.ascontiguousarray(rhs, dtype=np.float64))
