"""The map as obstacles: each component's `factor`-standard-deviation ellipsoid.

`EllipsoidObstacles.nearest(points)` answers the obstacle protocol of `models.obstacles`: the
Euclidean distance (n,) from each point to the nearest ellipsoid surface (0 inside one) and that
closest surface point (n, 3). Per ellipsoid the closest point is exact (in the ellipsoid's axes,
x_i = a_i^2 y_i / (t + a_i^2) with t the root of sum (a_i y_i / (t + a_i^2))^2 = 1, found by
bisection); ellipsoids are visited nearest lower bound first (centre distance minus the longest
semi-axis), so the nearest one is found without testing all of them.
"""
from __future__ import annotations

import numba
import numpy as np

from fg_engine.exponential import PlugInMixture


class ObstacleMapError(ValueError):
    """Malformed ellipsoids or factor."""


@numba.njit(cache=True)
def _closest_on_ellipsoid(y, axes):
    """Closest point on the ellipsoid sum (x_i / a_i)^2 = 1 to y (3,), both in the ellipsoid's axes."""
    sign = np.where(y < 0.0, -1.0, 1.0)
    z = np.maximum(np.abs(y), 1e-12)
    inside = (z[0] / axes[0]) ** 2 + (z[1] / axes[1]) ** 2 + (z[2] / axes[2]) ** 2 <= 1.0
    # solve in s = t + a_min^2 (> 0), so that t near -a_min^2 (inside, near a principal plane)
    # loses no precision: s + b_i = t + a_i^2 with b_i = a_i^2 - a_min^2 >= 0
    smallest = min(axes[0], axes[1], axes[2]) ** 2
    b = axes ** 2 - smallest
    lo = 0.0 if inside else smallest
    hi = smallest if inside else smallest + max(axes[0], axes[1], axes[2]) * np.sqrt(z[0] ** 2 + z[1] ** 2 + z[2] ** 2)
    for _ in range(200):
        s = 0.5 * (lo + hi)
        f = (axes[0] * z[0] / (s + b[0])) ** 2 + (axes[1] * z[1] / (s + b[1])) ** 2 + (axes[2] * z[2] / (s + b[2])) ** 2
        if f > 1.0:
            lo = s
        else:
            hi = s
    s = 0.5 * (lo + hi)
    x = np.empty(3)
    for i in range(3):
        x[i] = sign[i] * axes[i] ** 2 * z[i] / (s + b[i])
    return x, inside


@numba.njit(cache=True)
def _nearest(points, centres, rotations, axes, reach):
    n, m = points.shape[0], centres.shape[0]
    distance = np.full(n, np.inf)
    closest = np.full((n, 3), np.nan)
    bound = np.empty(m)
    for i in range(n):
        for k in range(m):
            d = points[i] - centres[k]
            bound[k] = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) - reach[k]
        for k in np.argsort(bound):
            if bound[k] >= distance[i]:
                break
            local = rotations[k].T @ (points[i] - centres[k])
            x, inside = _closest_on_ellipsoid(local, axes[k])
            surface = centres[k] + rotations[k] @ x
            gap = 0.0 if inside else np.sqrt(np.sum((surface - points[i]) ** 2))
            if gap < distance[i]:
                distance[i] = gap
                closest[i] = surface
            if distance[i] == 0.0:
                break
    return distance, closest


@numba.njit(cache=True)
def _within(points, centres, rotations, axes, reach, clearance):
    """(m,) whether each ellipsoid's surface is within `clearance` of any point (or holds one)."""
    m = centres.shape[0]
    near = np.zeros(m, np.bool_)
    for k in range(m):
        for i in range(points.shape[0]):
            d = points[i] - centres[k]
            if np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) - reach[k] > clearance:
                continue                                # farther than its longest semi-axis allows
            local = rotations[k].T @ d
            x, inside = _closest_on_ellipsoid(local, axes[k])
            if inside or np.sqrt(np.sum((x - local) ** 2)) <= clearance:
                near[k] = True
                break
    return near


class EllipsoidObstacles:
    """Ellipsoids {p : (p - mean)^T covariance^-1 (p - mean) <= factor^2}; means (m, 3),
    covariances (m, 3, 3) SPD, m may be 0."""

    def __init__(self, means: np.ndarray, covariances: np.ndarray, factor: float = 2.0) -> None:
        means = np.asarray(means, dtype=float).reshape(-1, 3)
        covariances = np.asarray(covariances, dtype=float).reshape(-1, 3, 3)
        if len(means) != len(covariances):
            raise ObstacleMapError(f"EllipsoidObstacles: {len(means)} means but {len(covariances)} covariances")
        if not (np.isfinite(factor) and factor > 0):
            raise ObstacleMapError(f"EllipsoidObstacles: factor must be finite and > 0, got {factor!r}")
        if not (np.isfinite(means).all() and np.isfinite(covariances).all()):
            raise ObstacleMapError("EllipsoidObstacles: means and covariances must be finite")
        variances, rotations = np.linalg.eigh(0.5 * (covariances + np.swapaxes(covariances, 1, 2)))
        if len(variances) and variances.min() <= 0:
            raise ObstacleMapError("EllipsoidObstacles: covariances must be positive definite")
        self.means, self.covariances, self.factor = means, covariances, float(factor)
        self._rotations = np.ascontiguousarray(rotations)
        self._axes = np.ascontiguousarray(self.factor * np.sqrt(variances))
        self._reach = self._axes.max(axis=1) if len(means) else np.zeros(0)

    @classmethod
    def from_mixture(cls, mixture: PlugInMixture, factor: float = 2.0, min_count: float = 5.0) -> "EllipsoidObstacles":
        """The components of a fitted map that have absorbed at least `min_count` points."""
        keep = mixture.counts >= min_count
        return cls(mixture.means[keep], mixture.covariances[keep], factor)

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
        if len(self.means) == 0:
            return np.full(len(points), np.inf), np.full((len(points), 3), np.nan)
        return _nearest(points, self.means, self._rotations, self._axes, self._reach)

    def without_near(self, points: np.ndarray, clearance: float) -> "EllipsoidObstacles":
        """The ellipsoids whose surface is farther than `clearance` (m) from every point (k, 3)
        (the ones around a target the hand must reach are not obstacles)."""
        points = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
        if not (np.isfinite(clearance) and clearance >= 0):
            raise ObstacleMapError(f"EllipsoidObstacles.without_near: clearance must be finite and >= 0, got {clearance!r}")
        keep = ~_within(points, self.means, self._rotations, self._axes, self._reach, float(clearance))
        return EllipsoidObstacles(self.means[keep], self.covariances[keep], self.factor)
