"""The obstacle query the controller's repulsors ask, and its first answerer, a list of spheres.

Any object with `nearest(points)` satisfies `ObstacleQuery`: later the perception map does. An
`ObstacleSource` hands out the query of the moment (`current()`), which a controller's obstacle
port is fed every tick (models.binding.ObstacleFeed): a source whose obstacles move or grow
updates what it returns and the controller follows without being rebuilt.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np


class ObstacleQuery(Protocol):
    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For points (n, 3): Euclidean distance (n,) to the nearest obstacle surface (>= 0) and
        that closest surface point (n, 3). Rows are inf / NaN when there is no obstacle."""
        ...


class SphereObstacles:
    """Obstacles as spheres; centres (m, 3) and radii (m,), m may be 0."""

    def __init__(self, centres: np.ndarray, radii: np.ndarray) -> None:
        # contiguous float arrays: the compiled queries take them as they are (one signature)
        centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        if radii.shape[0] != centres.shape[0]:
            raise ValueError(f"SphereObstacles: {centres.shape[0]} centres but {radii.shape[0]} radii")
        if (radii < 0).any() or not np.isfinite(radii).all() or not np.isfinite(centres).all():
            raise ValueError("SphereObstacles: radii must be finite and >= 0, centres finite")
        self.centres, self.radii = centres, radii

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(self.radii) == 0:
            return np.full(len(points), np.inf), np.full((len(points), 3), np.nan)
        offsets = points[:, None, :] - self.centres[None, :, :]          # (n, m, 3)
        centre_distance = np.linalg.norm(offsets, axis=2)                 # (n, m)
        surface_distance = centre_distance - self.radii[None, :]
        best = np.argmin(surface_distance, axis=1)
        rows = np.arange(len(points))
        direction = offsets[rows, best] / np.maximum(centre_distance[rows, best], 1e-12)[:, None]
        closest = self.centres[best] + direction * self.radii[best][:, None]
        return np.maximum(surface_distance[rows, best], 0.0), closest


class BoxObstacles:
    """Oriented boxes: centres (m, 3), half extents (m, 3), rotations (m, 3, 3) (world from box
    frame), m may be 0 (e.g. models.agent.facts.TaskFacts' obstacle boxes). A point inside a box
    is at distance 0 and its closest point is the nearest point of the box's surface."""

    def __init__(self, centres: np.ndarray, halves: np.ndarray, rotations: np.ndarray) -> None:
        # contiguous float arrays: the compiled queries take them as they are (one signature)
        self.centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        self.halves = np.ascontiguousarray(halves, dtype=float).reshape(-1, 3)
        self.rotations = np.ascontiguousarray(rotations, dtype=float).reshape(-1, 3, 3)
        if not (len(self.centres) == len(self.halves) == len(self.rotations)):
            raise ValueError(f"BoxObstacles: {len(self.centres)} centres, {len(self.halves)} half extents and "
                             f"{len(self.rotations)} rotations")
        if (self.halves < 0).any() or not (np.isfinite(self.halves).all() and np.isfinite(self.centres).all()):
            raise ValueError("BoxObstacles: half extents must be finite and >= 0, centres finite")
        if not np.allclose(np.einsum("mij,mkj->mik", self.rotations, self.rotations), np.eye(3), atol=1e-6):
            raise ValueError("BoxObstacles: rotations must be orthonormal")

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(self.centres) == 0:
            return np.full(len(points), np.inf), np.full((len(points), 3), np.nan)
        local = np.matmul(points[None] - self.centres[:, None], self.rotations)                    # (m, n, 3) box frames
        clamped = np.clip(local, -self.halves[:, None], self.halves[:, None])
        gap = local - clamped
        outside = np.sqrt(np.einsum("mnk,mnk->mn", gap, gap))                                      # (m, n)
        best = np.argmin(outside, axis=0)
        rows = np.arange(len(points))
        closest_local = clamped[best, rows]
        inside = outside[best, rows] <= 0.0
        if inside.any():                    # to the nearest face: the axis with the least depth
            p_local, halves = local[best[inside], rows[inside]], self.halves[best[inside]]
            axis = np.argmin(halves - np.abs(p_local), axis=1)
            k = np.arange(len(axis))
            p_local[k, axis] = np.where(p_local[k, axis] >= 0, 1.0, -1.0) * halves[k, axis]
            closest_local[inside] = p_local
        closest = self.centres[best] + np.einsum("nij,nj->ni", self.rotations[best], closest_local)
        return outside[best, rows], closest


class ObstacleSource(Protocol):
    def current(self) -> ObstacleQuery:
        """The obstacles as they are now."""
        ...


class StaticObstacles:
    """A source that always answers with the same query (e.g. spheres from the privileged scene)."""

    def __init__(self, query: ObstacleQuery) -> None:
        self.query = query

    def current(self) -> ObstacleQuery:
        return self.query


class MovingSpheres:
    """Spheres whose centres (m, 3) the owner moves between ticks (`move`); radii fixed (m,)."""

    def __init__(self, centres: np.ndarray, radii: np.ndarray) -> None:
        self.spheres = SphereObstacles(centres, radii)

    def move(self, centres: np.ndarray) -> None:
        centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        if centres.shape != self.spheres.centres.shape or not np.isfinite(centres).all():
            raise ValueError(f"MovingSpheres: centres must be {self.spheres.centres.shape} finite numbers")
        self.spheres.centres = centres

    def current(self) -> ObstacleQuery:
        return self.spheres


#: the query of an empty scene (distance inf everywhere)
NO_OBSTACLES = SphereObstacles(np.zeros((0, 3)), np.zeros(0))
