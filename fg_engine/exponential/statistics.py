"""Sufficient statistics of the mixture: what the map keeps of the points instead of the points.

For K components, with responsibilities r_nk of point n = (x_n, c_n):
counts (K,) = sum_n r_nk; sum_x (K, 3) = sum_n r_nk x_n; sum_xx (K, 3, 3) = sum_n r_nk x_n x_n^T;
sum_c (K, 3) = sum_n r_nk c_n; sum_cc (K,) = sum_n r_nk |c_n|^2;
sum_r_log_r (K,) = sum_n r_nk ln r_nk (the assignment entropy term of the ELBO).
Memory is fixed by K, whatever the number of points absorbed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(eq=False)
class SufficientStatistics:
    counts: np.ndarray
    sum_x: np.ndarray
    sum_xx: np.ndarray
    sum_c: np.ndarray
    sum_cc: np.ndarray
    sum_r_log_r: np.ndarray

    @classmethod
    def zeros(cls, components: int) -> "SufficientStatistics":
        return cls(np.zeros(components), np.zeros((components, 3)), np.zeros((components, 3, 3)),
                   np.zeros((components, 3)), np.zeros(components), np.zeros(components))

    def arrays(self) -> tuple[np.ndarray, ...]:
        return self.counts, self.sum_x, self.sum_xx, self.sum_c, self.sum_cc, self.sum_r_log_r

    def plus(self, other: "SufficientStatistics") -> "SufficientStatistics":
        return SufficientStatistics(*(a + b for a, b in zip(self.arrays(), other.arrays())))

    def add(self, other: "SufficientStatistics") -> None:
        """In place: self += other."""
        for a, b in zip(self.arrays(), other.arrays()):
            a += b

    def clear(self, components: np.ndarray | None = None) -> None:
        """Zero all components, or only `components` (indices or a boolean mask)."""
        for a in self.arrays():
            if components is None:
                a[...] = 0.0
            else:
                a[components] = 0.0

    def copy(self) -> "SufficientStatistics":
        return SufficientStatistics(*(a.copy() for a in self.arrays()))
