"""Which components each point is compared with in the E-step.

`AllComponents` is exact CAVI. `NearestComponents(k)` is the spatial pruning that makes a frame
cheap at large K: each point's responsibilities are restricted to the k components whose means are
nearest to it (Euclidean, exact k nearest on a grid over the means); every other component gets
r_nk = 0 for that point. The approximation drops the mass of components that are far by mean but wide enough to
reach the point; with k well above the number of components that overlap anywhere it is small.
Components seeded during a frame are compared only with the points within reach of them (the
rule's `seed_reach` prior standard deviations), the others' share from them being below e^-18.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.exponential.nearest import k_nearest, within_reach


class CandidateSearch(ABC):
    @abstractmethod
    def candidates(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        """Component ids (1 or n, k) int64, -1 padded, for points xyz (n, 3); `means` (m, 3) are the
        active components' means and `ids` (m,) their ids."""

    def added(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        """Extra candidates for components added during a frame (joined to the earlier ones)."""
        return self.candidates(means, ids, xyz)

    def affected(self, means: np.ndarray, xyz: np.ndarray, reach: float) -> np.ndarray:
        """Bool (n,): the points whose responsibilities are redone when components with `means` (m, 3)
        are added; every point here (exact)."""
        return np.ones(len(xyz), dtype=bool)


class AllComponents(CandidateSearch):
    """Every active component for every point (one shared row): exact responsibilities."""

    def candidates(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        return np.asarray(ids, dtype=np.int64)[None, :]


class NearestComponents(CandidateSearch):
    """The `count` components with the nearest means (fg_engine.exponential.nearest); components seeded
    during a frame add their `added_count` nearest to each point."""

    def __init__(self, count: int = 16, added_count: int = 4) -> None:
        for name, value in (("count", count), ("added_count", added_count)):
            if int(value) != value or value < 1:
                raise ModelError(f"NearestComponents needs a positive integer {name}, got {value!r}")
        self.count, self.added_count = int(count), int(added_count)

    def added(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        return NearestComponents(self.added_count).candidates(means, ids, xyz)

    def affected(self, means: np.ndarray, xyz: np.ndarray, reach: float) -> np.ndarray:
        """Only the points closer than `reach` (m) to an added component (squared distances below
        reach^2, as a KD-tree query bounded by `reach` finds them)."""
        means = np.asarray(means, dtype=float).reshape(-1, 3)
        order = np.argsort(means[:, 0], kind="stable")
        return within_reach(np.ascontiguousarray(means[order]), np.ascontiguousarray(xyz, dtype=float), float(reach))

    def candidates(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) <= self.count:
            return ids[None, :]
        return ids[k_nearest(means, xyz, self.count)]
