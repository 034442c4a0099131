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
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        radii = np.asarray(radii, dtype=float).reshape(-1)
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
        centres = np.asarray(centres, dtype=float).reshape(-1, 3)
        if centres.shape != self.spheres.centres.shape or not np.isfinite(centres).all():
            raise ValueError(f"MovingSpheres: centres must be {self.spheres.centres.shape} finite numbers")
        self.spheres.centres = centres

    def current(self) -> ObstacleQuery:
        return self.spheres


#: the query of an empty scene (distance inf everywhere)
NO_OBSTACLES = SphereObstacles(np.zeros((0, 3)), np.zeros(0))
