"""A static sparse LU for the fused Gauss-Newton plan's implicit step (fg_engine.continuous.fused_flow).

The matrix A = I/h + H - D + lambda I of the implicit step has a sparsity pattern fixed by the
level's factors: a factor couples the slots its Jacobian's columns share rows in (`mark_block`),
D couples a row to its next row, and the proprioceptive factors only touch the diagonal. The plan
numbers its slots in the order `elimination_order` gives its variables' blocks (minimum degree:
little fill-in, and each block's slots stay contiguous for the kernels). `symbolic_lu` runs the
elimination (no pivoting, in slot order) once on that pattern at lowering time and returns the
fill-in and, per pivot k, the rows below it and the columns right of it that are structurally
nonzero. `sparse_lu_solve` then does exactly the arithmetic of a dense Gaussian elimination
restricted to those entries (the skipped entries are exact zeros), and `clear_pattern` zeroes
only the entries the kernels can write.
"""
from __future__ import annotations

import hashlib

import numpy as np

from fg_engine.compiled import helper


#: symbolic factorisations by pattern, shared by every plan of the process (the same controller
#: declared again, e.g. one agent per episode, has the same patterns); the oldest entry goes first
_FACTORED: dict[tuple, dict] = {}
_FACTORED_KEPT = 64

#: runs of a pivot row closer than this many columns merge into one inner loop (the merged-in
#: zeros cost a few products; at 8 rather than 2, the arm's implicit step took about 6 % less)
RUN_GAP = 8


def symbolic_lu(pattern: np.ndarray, gap: int = RUN_GAP) -> dict:
    """`factor_symbolically(pattern, gap)`, computed once per pattern and process: the arrays
    returned are shared between callers (read them, never write them)."""
    pattern = np.asarray(pattern, bool)
    key = (pattern.shape, gap, hashlib.sha1(np.packbits(pattern).tobytes()).digest())
    entry = _FACTORED.get(key)
    if entry is None:
        if len(_FACTORED) >= _FACTORED_KEPT:
            del _FACTORED[next(iter(_FACTORED))]
        entry = _FACTORED[key] = factor_symbolically(pattern, gap)
    return entry


def factor_symbolically(pattern: np.ndarray, gap: int = RUN_GAP) -> dict:
    """pattern: (N, N) bool, the entries the assembly may write (the diagonal included).

    Returns int64 arrays: lower_ptr (N + 1,), lower_idx (rows i > k with A[i, k] != 0 after
    fill, per pivot k), upper_ptr (N + 1,), upper_runs (R, 2) (the columns j > k with
    A[k, j] != 0 as runs start:stop, runs closer than `gap` columns merged: fewer, longer
    inner loops; the merged-in columns of row k are exact zeros, so they change nothing), and
    flat (nnz,) the flat indices i * N + j of every entry the assembly or the elimination
    writes (what clearing must zero).
    """
    filled = np.array(pattern, bool)
    n = filled.shape[0]
    np.fill_diagonal(filled, True)
    written = filled.copy()
    lower, upper = [], []
    for k in range(n):
        rows = k + 1 + np.flatnonzero(filled[k + 1:, k])
        cols = k + 1 + np.flatnonzero(filled[k, k + 1:])
        filled[np.ix_(rows, cols)] = True
        lower.append(rows)
        runs: list[list[int]] = []
        for j in cols:
            if runs and j - runs[-1][1] <= gap:
                runs[-1][1] = j + 1
            else:
                runs.append([j, j + 1])
        for start, stop in runs:
            written[rows, start:stop] = True
        upper.append(np.array(runs, np.int64).reshape(-1, 2))
    written |= filled
    ptr = lambda parts: np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(np.int64)  # noqa: E731
    return dict(lower_ptr=ptr(lower), lower_idx=np.concatenate(lower).astype(np.int64), upper_ptr=ptr(upper),
                upper_runs=np.concatenate(upper).astype(np.int64).reshape(-1, 2),
                flat=np.flatnonzero(written.ravel()).astype(np.int64))


def elimination_order(linked: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """An order of B blocks (B,) for eliminating them with little fill-in: greedy minimum degree,
    a block's degree being the summed size of its neighbours not eliminated yet; eliminating a
    block joins its neighbours (their fill-in); ties go to the earlier block. linked (B, B) bool:
    which blocks share entries of the matrix (symmetric); sizes (B,): each block's length."""
    linked = np.array(linked, bool)
    np.fill_diagonal(linked, False)
    sizes = np.asarray(sizes, np.int64)
    alive, order = np.ones(len(sizes), bool), []
    for _ in range(len(sizes)):
        degree = np.where(alive, (linked & alive) @ sizes, np.iinfo(np.int64).max)
        block = int(np.argmin(degree))
        neighbours = np.flatnonzero(linked[block] & alive)
        linked[np.ix_(neighbours, neighbours)] = True
        linked[neighbours, neighbours] = False
        alive[block] = False
        order.append(block)
    return np.array(order, np.int64)


def mark_block(pattern: np.ndarray, slots, lo=None, hi=None) -> None:
    """Mark the entries of H one factor writes: J^T Pi J over its columns' slots (K,) (-1: not
    updated). lo, hi (K,): the rows lo:hi outside which each column of J is zero (None: dense)."""
    slots = np.asarray(slots, np.int64)
    keep = slots >= 0
    if lo is None:
        touches = np.ones((len(slots), len(slots)), bool)
    else:
        lo, hi = np.asarray(lo), np.asarray(hi)
        touches = np.maximum.outer(lo, lo) < np.minimum.outer(hi, hi)
    touches &= keep[:, None] & keep[None, :]
    rows, cols = np.nonzero(touches)
    pattern[slots[rows], slots[cols]] = True


@helper
def clear_pattern(A, flat):
    """Zero the entries of A (N, N) listed by flat index."""
    view = A.reshape(-1)
    for p in flat:
        view[p] = 0.0


@helper
def sparse_lu_solve(A, b, x, lower_ptr, lower_idx, upper_ptr, upper_runs):
    """Solve A x = b into x (A is overwritten by U, b by the forward sweep)."""
    n = A.shape[0]
    flat = A.reshape(-1)                       # row slices: contiguous inner loops
    for k in range(n):
        inv = 1.0 / A[k, k]
        u0, u1 = upper_ptr[k], upper_ptr[k + 1]
        for p in range(lower_ptr[k], lower_ptr[k + 1]):
            i = lower_idx[p]
            f = A[i, k] * inv
            if f != 0.0:
                for q in range(u0, u1):
                    start, stop = upper_runs[q, 0], upper_runs[q, 1]
                    target, pivot = flat[i * n + start:i * n + stop], flat[k * n + start:k * n + stop]
                    for j in range(stop - start):
                        target[j] -= f * pivot[j]
                b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for q in range(upper_ptr[i], upper_ptr[i + 1]):
            for j in range(upper_runs[q, 0], upper_runs[q, 1]):
                s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
