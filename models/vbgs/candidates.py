"""The E-step's candidate components for the agent's map: the same exact k nearest means as
scipy's cKDTree (and `fg_engine.exponential.NearestComponents`), at a cost that does not grow with
the distance from the points to the means.

The grid search of fg_engine.exponential.nearest visits growing rings of cells until the k-th best
distance is covered, so a point far outside the means' bounding box costs rings out to that
distance: a camera looking into a room the map has not seen yet (every point far from every mean)
made a frame take about 0.3 s instead of 0.04 s on the agent's map. A KD-tree answers 16,384
points in about 20 ms whatever their distance; `fg_engine.exponential.cell_nearest` shares one
candidate list among the points of each small cell and answers in about 6 ms (one thread, the
agent's TidyHouse frames). Its rows are cKDTree's bit for bit except where distances tie exactly
(the order among equals is the tree's own): those rows are asked of the tree itself.
"""
from __future__ import annotations

import numpy as np

from fg_engine.exponential import NearestComponents
from fg_engine.exponential.cell_nearest import cell_k_nearest


class TreeNearestComponents(NearestComponents):
    """NearestComponents(count, added_count) answered as a KD-tree over the means answers it."""

    def candidates(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) <= self.count:
            return ids[None, :]
        means, xyz = np.asarray(means, float), np.asarray(xyz, float)
        nearest, tied = cell_k_nearest(means, xyz, self.count)
        if tied.any():
            from scipy.spatial import cKDTree    # lazily: scipy.spatial costs 0.25 s at import
            rows = np.flatnonzero(tied)
            nearest[rows] = cKDTree(means).query(xyz[rows], k=self.count, workers=1)[1]
        return ids[nearest]

    def added(self, means: np.ndarray, ids: np.ndarray, xyz: np.ndarray) -> np.ndarray:
        return TreeNearestComponents(self.added_count).candidates(means, ids, xyz)
