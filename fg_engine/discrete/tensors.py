"""Small tensor helpers shared by the discrete factors, planner and rules.

`MINVAL` and `log_stable` follow pymdp 1.0 exactly (log of the table clipped at float64 eps), so
messages and expected free energies agree with it to rounding.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

#: floor applied before every logarithm of a probability table (pymdp's MINVAL)
MINVAL = float(np.finfo(float).eps)


def log_stable(x: np.ndarray) -> np.ndarray:
    """ln(max(x, eps)), elementwise."""
    return np.log(np.maximum(x, MINVAL))


def softmax(x: np.ndarray, axis: int = -1) -> np.ndarray:
    z = x - np.max(x, axis=axis, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=axis, keepdims=True)


def contract(table: np.ndarray, beliefs: Sequence[np.ndarray], keep: int | None = None) -> np.ndarray:
    """Sum `table` (n_0, ..., n_k) against beliefs[i] (n_i,) on every axis except `keep`.

    Returns shape (n_keep,), or a scalar array when keep is None.
    """
    out = table
    for axis in range(table.ndim - 1, -1, -1):
        if axis == keep:
            continue
        if axis == out.ndim - 1:
            out = out @ beliefs[axis]
        else:
            out = np.tensordot(out, beliefs[axis], axes=([axis], [0]))
    return out


def one_hot(index: int, size: int) -> np.ndarray:
    out = np.zeros(size)
    out[index] = 1.0
    return out


def entropy_rows(table: np.ndarray) -> np.ndarray:
    """-sum_o table[o, ...] ln table[o, ...] over axis 0, zeros contributing 0 (pymdp's stable_xlogx)."""
    return -(table * log_stable(table)).sum(axis=0)
