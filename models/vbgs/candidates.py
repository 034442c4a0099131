"""The E-step's candidate components found with a KD-tree: the same exact k nearest means as
`fg_engine.exponential.NearestComponents`, at a cost that does not grow with the distance from
the points to the means.

The grid search of fg_engine.exponential.nearest visits growing rings of cells until the k-th best
distance is covered, so a point far outside the means' bounding box costs rings out to that
distance: a camera looking into a room the map has not seen yet (every point far from every mean)
made a frame take about 0.3 s instead of 0.04 s on the agent's map. scipy's cKDTree answers the
same query in about 60 ms for 16,384 points whatever their distance (one thread).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fg_engine.exponential import NearestComponents


class TreeNearestComponents(NearestComponents):
    """NearestComponents(count, added_count) answered by a KD-tree over the means."""

    def candidates(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) <= self.count:
            return ids[None, :]
        _, nearest = cKDTree(np.asarray(means, float)).query(np.asarray(xyz, float), k=self.count, workers=1)
        return ids[nearest]

    def added(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        return TreeNearestComponents(self.added_count).candidates(means, ids, xyz)
