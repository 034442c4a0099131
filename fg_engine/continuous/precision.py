"""Precisions of Gaussian factors: a scalar, a per-component vector, or a full matrix.

Every Gaussian factor owns one (DESIGN.md section 9: precisions belong to factors). `weigh(eps)`
returns Pi eps and `quadratic(eps)` returns eps^T Pi eps for an error eps of shape (m,).
"""
from __future__ import annotations

import numpy as np

from fg_engine.replacements import Parameterised
from fg_engine.errors import InvalidEntryError, ShapeError


class Precision(Parameterised):
    """Pi of shape (), (m,) (diagonal) or (m, m) (symmetric, positive semi-definite)."""

    parameters = frozenset({"value", "diagonal"})

    def __init__(self, value, dim: int, owner: str = "") -> None:
        value = np.asarray(value, dtype=float)
        if value.ndim == 0:
            value = np.full(dim, float(value))
        if value.shape not in ((dim,), (dim, dim)):
            raise ShapeError(f"precision of {owner!r} has shape {value.shape}, expected (), ({dim},) or ({dim}, {dim})")
        if not np.isfinite(value).all():
            raise InvalidEntryError(f"precision of {owner!r} has non-finite entries")
        if value.ndim == 1 and (value < 0).any():
            raise InvalidEntryError(f"precision of {owner!r} has negative entries")
        if value.ndim == 2 and not np.allclose(value, value.T):
            raise InvalidEntryError(f"precision matrix of {owner!r} is not symmetric")
        self.value = value
        self.diagonal = value.ndim == 1

    def weigh(self, eps: np.ndarray) -> np.ndarray:
        return self.value * eps if self.diagonal else self.value @ eps

    def quadratic(self, eps: np.ndarray) -> float:
        return float(eps @ self.weigh(eps))

    def matrix(self) -> np.ndarray:
        """Pi as an (m, m) matrix."""
        return np.diag(self.value) if self.diagonal else self.value
