"""The map as obstacles: each component's `factor`-standard-deviation ellipsoid.

`EllipsoidObstacles.nearest(points)` answers the obstacle protocol of `models.obstacles`: the
Euclidean distance (n,) from each point to the nearest ellipsoid surface (0 inside one) and that
closest surface point (n, 3). Per ellipsoid the closest point is exact (in the ellipsoid's axes,
x_i = a_i^2 y_i / (t + a_i^2) with t the root of sum (a_i y_i / (t + a_i^2))^2 = 1, found by
bisection); ellipsoids are visited nearest lower bound first (centre distance minus the longest
semi-axis), so the nearest one is found without testing all of them.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper, kernel
from fg_engine.exponential import PlugInMixture


class ObstacleMapError(ValueError):
    """Malformed ellipsoids or factor."""


@helper
def _closest_local(y0, y1, y2, a0, a1, a2):
    """Closest point (x0, x1, x2) on the ellipsoid sum (x_i / a_i)^2 = 1 to y, both in the
    ellipsoid's axes, and whether y is inside (scalars: no array is allocated per call)."""
    z0, z1, z2 = max(abs(y0), 1e-12), max(abs(y1), 1e-12), max(abs(y2), 1e-12)
    inside = (z0 / a0) ** 2 + (z1 / a1) ** 2 + (z2 / a2) ** 2 <= 1.0
    # solve in s = t + a_min^2 (> 0), so that t near -a_min^2 (inside, near a principal plane)
    # loses no precision: s + b_i = t + a_i^2 with b_i = a_i^2 - a_min^2 >= 0
    smallest = min(a0, a1, a2) ** 2
    b0, b1, b2 = a0 * a0 - smallest, a1 * a1 - smallest, a2 * a2 - smallest
    lo = 0.0 if inside else smallest
    hi = smallest if inside else smallest + max(a0, a1, a2) * np.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    for _ in range(200):                   # bisection to the last bit (about 60 halvings)
        s = 0.5 * (lo + hi)
        if s <= lo or s >= hi:
            break
        f = (a0 * z0 / (s + b0)) ** 2 + (a1 * z1 / (s + b1)) ** 2 + (a2 * z2 / (s + b2)) ** 2
        if f > 1.0:
            lo = s
        else:
            hi = s
    s = 0.5 * (lo + hi)
    x0 = a0 * a0 * z0 / (s + b0)
    x1 = a1 * a1 * z1 / (s + b1)
    x2 = a2 * a2 * z2 / (s + b2)
    return (x0 if y0 >= 0.0 else -x0), (x1 if y1 >= 0.0 else -x1), (x2 if y2 >= 0.0 else -x2), inside


@helper
def _surface_gap(point, centre, rotation, axes):
    """(distance to the ellipsoid's surface (0 inside), that surface point's coordinates)."""
    d0, d1, d2 = point[0] - centre[0], point[1] - centre[1], point[2] - centre[2]
    y0 = rotation[0, 0] * d0 + rotation[1, 0] * d1 + rotation[2, 0] * d2          # rotation^T d
    y1 = rotation[0, 1] * d0 + rotation[1, 1] * d1 + rotation[2, 1] * d2
    y2 = rotation[0, 2] * d0 + rotation[1, 2] * d1 + rotation[2, 2] * d2
    x0, x1, x2, inside = _closest_local(y0, y1, y2, axes[0], axes[1], axes[2])
    c0 = centre[0] + rotation[0, 0] * x0 + rotation[0, 1] * x1 + rotation[0, 2] * x2
    c1 = centre[1] + rotation[1, 0] * x0 + rotation[1, 1] * x1 + rotation[1, 2] * x2
    c2 = centre[2] + rotation[2, 0] * x0 + rotation[2, 1] * x1 + rotation[2, 2] * x2
    gap = 0.0 if inside else np.sqrt((c0 - point[0]) ** 2 + (c1 - point[1]) ** 2 + (c2 - point[2]) ** 2)
    return gap, c0, c1, c2


@kernel
def _nearest(points, centres, rotations, axes, reach):
    n, m = points.shape[0], centres.shape[0]
    distance = np.full(n, np.inf)
    closest = np.full((n, 3), np.nan)
    bound = np.empty(m)
    for i in range(n):
        p0, p1, p2 = points[i, 0], points[i, 1], points[i, 2]
        for k in range(m):
            bound[k] = np.sqrt((p0 - centres[k, 0]) ** 2 + (p1 - centres[k, 1]) ** 2 + (p2 - centres[k, 2]) ** 2) \
                - reach[k]
        # visit the ellipsoids by increasing lower bound until it exceeds the best gap found
        # (a selection per visit: only a few are visited, a full sort costs more)
        while True:
            k = -1
            for j in range(m):
                if bound[j] < distance[i] and (k < 0 or bound[j] < bound[k]):
                    k = j
            if k < 0:
                break
            bound[k] = np.inf
            gap, c0, c1, c2 = _surface_gap(points[i], centres[k], rotations[k], axes[k])
            if gap < distance[i]:
                distance[i] = gap
                closest[i, 0], closest[i, 1], closest[i, 2] = c0, c1, c2
            if distance[i] == 0.0:
                break
    return distance, closest


@kernel
def _within(points, centres, rotations, axes, reach, clearance):
    """(m,) whether each ellipsoid's surface is within `clearance` of any point (or holds one)."""
    m = centres.shape[0]
    near = np.zeros(m, np.bool_)
    for k in range(m):
        for i in range(points.shape[0]):
            d = points[i] - centres[k]
            if np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) - reach[k] > clearance:
                continue                                # farther than its longest semi-axis allows
            if _surface_gap(points[i], centres[k], rotations[k], axes[k])[0] <= clearance:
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
