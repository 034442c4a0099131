"""The obstacle queries the controller asks every tick, compiled (numba): the nearest sphere or box
surface to points (the twins of models.obstacles' SphereObstacles.nearest and BoxObstacles.nearest,
the same operations), the sample points along the arm's segments, each segment repulsor's choice
among its samples, and the obstacle switch's range check (models.haif.schedule). Used by
models.haif.obstacle_force (ObstaclePort, SegmentRepulsor) and its lowering
(models.haif.lowering_dynamics)."""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper, kernel


@kernel(inline="always")
def _nearest_sphere(points, i, columns, radii, centre_distance, surface):
    """(index, surface distance, centre distance) of the sphere whose surface is nearest to
    points[i] (the first of equals; a NaN distance at the first sphere stays), m >= 1 spheres.
    columns (3, m): the centres' coordinates by axis; centre_distance, surface (m,): scratch.
    Every distance first, in a loop without branches (it vectorises), then the choice: twice as
    fast as one loop that chooses as it goes, and the same operations."""
    px, py, pz = points[i, 0], points[i, 1], points[i, 2]
    for k in range(radii.shape[0]):
        d0, d1, d2 = px - columns[0, k], py - columns[1, k], pz - columns[2, k]
        centre_distance[k] = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        surface[k] = centre_distance[k] - radii[k]
    best, best_surface = 0, np.inf
    for k in range(radii.shape[0]):
        if surface[k] < best_surface or k == 0:
            best, best_surface = k, surface[k]
    return best, best_surface, centre_distance[best]


@kernel
def sphere_nearest(points, centres, radii):
    """The numba twin of models.obstacles.SphereObstacles.nearest (the same operations in the same
    order, tested equal to it): distance (n,) to the nearest sphere surface and that point (n, 3)."""
    n, m = points.shape[0], centres.shape[0]
    distance, closest = np.full(n, np.inf), np.full((n, 3), np.nan)
    if m == 0:
        return distance, closest
    columns, centre_distance, surface = np.ascontiguousarray(centres.T), np.empty(m), np.empty(m)
    for i in range(n):
        best, best_surface, best_centre = _nearest_sphere(points, i, columns, radii, centre_distance, surface)
        scale = max(best_centre, 1e-12)
        for c in range(3):
            closest[i, c] = centres[best, c] + (points[i, c] - centres[best, c]) / scale * radii[best]
        distance[i] = max(best_surface, 0.0)
    return distance, closest


SKIP_MARGIN = 1e-6     # m: far above the rounding of a distance bound, so a skipped box is never the nearest


@kernel
def box_nearest(points, centres, halves, rotations):
    """The numba twin of models.obstacles.BoxObstacles.nearest (tested equal to it to 1e-12): the
    distance (n,) to the nearest box surface (0 inside) and that surface point (n, 3)."""
    n, m = points.shape[0], centres.shape[0]
    distance, closest = np.full(n, np.inf), np.full((n, 3), np.nan)
    if m == 0:
        return distance, closest
    local, clamped, reach = np.empty(3), np.empty(3), np.empty(m)
    for k in range(m):                      # the radius of each box's bounding sphere
        reach[k] = np.sqrt(halves[k, 0] ** 2 + halves[k, 1] ** 2 + halves[k, 2] ** 2)
    for i in range(n):
        best, best_gap = 0, np.inf
        for k in range(m):
            if k > 0:                       # |p - c| - reach <= gap: a box whose bound is clearly
                d2 = 0.0                    # beyond the best gap cannot be chosen (same answer)
                for j in range(3):
                    d2 += (points[i, j] - centres[k, j]) ** 2
                if (best_gap + SKIP_MARGIN + reach[k]) ** 2 < d2:
                    continue
            gap2 = 0.0
            for c in range(3):
                value = 0.0
                for j in range(3):
                    value += (points[i, j] - centres[k, j]) * rotations[k, j, c]
                bounded = min(max(value, -halves[k, c]), halves[k, c])
                gap2 += (value - bounded) * (value - bounded)
            gap = np.sqrt(gap2)
            if gap < best_gap or k == 0:
                best, best_gap = k, gap
        for c in range(3):
            value = 0.0
            for j in range(3):
                value += (points[i, j] - centres[best, j]) * rotations[best, j, c]
            local[c] = value
            clamped[c] = min(max(value, -halves[best, c]), halves[best, c])
        if best_gap <= 0.0:                 # inside: to the nearest face, the axis of least depth
            axis, depth = 0, np.inf
            for c in range(3):
                if halves[best, c] - abs(local[c]) < depth:
                    axis, depth = c, halves[best, c] - abs(local[c])
            clamped[:] = local
            clamped[axis] = (1.0 if local[axis] >= 0 else -1.0) * halves[best, axis]
        for r in range(3):
            closest[i, r] = centres[best, r] + (rotations[best, r, 0] * clamped[0] + rotations[best, r, 1] * clamped[1]
                                                + rotations[best, r, 2] * clamped[2])
        distance[i] = best_gap
    return distance, closest


def along_segments(beliefs: list, fractions: np.ndarray) -> np.ndarray:
    """((k - 1) * S, 3) points at `fractions` (S,) of the way along each segment between the
    consecutive pose beliefs' positions (k beliefs; a segment's samples together, root side first)."""
    ends = np.array([np.asarray(b.mean)[0, :3] for b in beliefs])
    fractions = np.asarray(fractions, float).reshape(1, -1, 1)
    return (ends[:-1, None, :] + fractions * (ends[1:] - ends[:-1])[:, None, :]).reshape(-1, 3)


@kernel
def segment_samples(X, own, other, fractions):
    """The points SegmentRepulsor.refresh asks for, for n repulsors at once (the same operations):
    own, other (n,): X offsets of the two ends' positions; returns (n * S, 3), S = fractions.size."""
    n, S = own.shape[0], fractions.shape[0]
    points = np.empty((n * S, 3))
    for k in range(n):
        for j in range(S):
            for c in range(3):
                start = X[own[k] + c]
                points[k * S + j, c] = start + fractions[j] * (X[other[k] + c] - start)
    return points


@helper
def _all_finite(values):
    for v in values.ravel():
        if not np.isfinite(v):
            return False
    return True


@kernel
def spheres_within(X, own, other, fractions, centres, radii, reach):
    """np.min(sphere_nearest(segment_samples(X, own, other, fractions), centres, radii)[0]) < reach
    in one compiled call (the obstacle switch asks it every tick; the Python calls around the
    kernels were most of its cost). NaN distances make it False, as np.min's NaN does. With every
    sample, centre and radius finite no distance is NaN, so the first sample within reach
    answers (the same distances, without the others or any surface point)."""
    points = segment_samples(X, own, other, fractions)
    if centres.shape[0] == 0 or not (_all_finite(points) and _all_finite(centres) and _all_finite(radii)):
        distance, _ = sphere_nearest(points, centres, radii)
        return distance.min() < reach
    m = centres.shape[0]
    columns, centre_distance, surface = np.ascontiguousarray(centres.T), np.empty(m), np.empty(m)
    for i in range(points.shape[0]):
        if max(_nearest_sphere(points, i, columns, radii, centre_distance, surface)[1], 0.0) < reach:
            return True
    return False


@kernel
def boxes_within(X, own, other, fractions, centres, halves, rotations, reach):
    """np.min(box_nearest(segment_samples(X, own, other, fractions), ...)[0]) < reach in one
    compiled call (the switch's range check against boxes; NaN makes it False, as np.min's NaN)."""
    distance, _ = box_nearest(segment_samples(X, own, other, fractions), centres, halves, rotations)
    return distance.min() < reach


@helper
def nearest_samples(distance, closest, fractions, gamma, s, inside, point, near):
    """SegmentRepulsor.refresh's choice per repulsor k from the answers for its S samples
    (distance (n * S,), closest (n * S, 3)): the nearest sample (np.argmin: the first minimum, or
    the first NaN), in range if finite and below gamma[k]; writes s, inside, point (n, 3), near."""
    S = fractions.shape[0]
    for k in range(gamma.shape[0]):
        best = 0
        for j in range(S):
            d = distance[k * S + j]
            if np.isnan(d):
                best = j
                break
            if d < distance[k * S + best]:
                best = j
        d = distance[k * S + best]
        near[k] = np.isfinite(d) and d < gamma[k]
        s[k], inside[k] = fractions[best], d <= 0.0
        for c in range(3):
            point[k, c] = closest[k * S + best, c]


@helper
def segment_normals(X, own, other, s, inside, point, normal):
    """SegmentRepulsor.refresh's normal for n repulsors (the same operations): e0 = sign (c - p0)
    at p0 = own + s (other - own), sign -1 inside; normal (n, 3) <- e0 / |e0| (0 where |e0| = 0)."""
    for k in range(s.shape[0]):
        sign = -1.0 if inside[k] else 1.0
        norm2 = 0.0
        for c in range(3):
            start = X[own[k] + c]
            normal[k, c] = sign * (point[k, c] - (start + s[k] * (X[other[k] + c] - start)))
            norm2 += normal[k, c] * normal[k, c]
        norm = np.sqrt(norm2)
        for c in range(3):
            normal[k, c] = normal[k, c] / norm if norm > 0.0 else 0.0


@kernel
def refresh_sphere_segments(X, own, other, fractions, centres, radii, par, par_at, force_on, index, changed,
                            s, inside, point, normal, near):
    """segment_samples, sphere_nearest and the repulsors' choice (refresh_from) in one call, for
    n repulsors of one sphere query; returns whether any is near."""
    points = segment_samples(X, own, other, fractions)
    distance, closest = sphere_nearest(points, centres, radii)
    return refresh_from(X, own, other, fractions, distance, closest, par, par_at, force_on, index, changed,
                        s, inside, point, normal, near)


@kernel
def refresh_box_segments(X, own, other, fractions, centres, halves, rotations, par, par_at, force_on, index, changed,
                         s, inside, point, normal, near):
    """refresh_sphere_segments for a box query (box_nearest)."""
    points = segment_samples(X, own, other, fractions)
    distance, closest = box_nearest(points, centres, halves, rotations)
    return refresh_from(X, own, other, fractions, distance, closest, par, par_at, force_on, index, changed,
                        s, inside, point, normal, near)


@kernel
def refresh_from(X, own, other, fractions, distance, closest, par, par_at, force_on, index, changed,
                 s, inside, point, normal, near):
    """nearest_samples and segment_normals for n repulsors from their samples' answers (distance
    (n * S,), closest (n * S, 3)), the same operations as SegmentRepulsor.refresh (so the same
    numbers; one call instead of several numpy and numba calls per tick, most of a tick's cost
    with obstacles near): par at par_at[k] (gain, gamma, s, inside, point (3), normal (3)) gets
    each one's s, inside, point and normal, force_on[index[k]] whether it is near; changed (n,)
    <- whether it was near before or is now (its own state to update). Writes s (n,), inside
    (n,), point (n, 3), normal (n, 3), near (n,) (the caller's buffers: five arrays returned to
    Python cost more than the queries); returns whether any is near."""
    n = own.shape[0]
    gamma = np.empty(n)
    for k in range(n):
        gamma[k] = par[par_at[k] + 1]
    nearest_samples(distance, closest, fractions, gamma, s, inside, point, near)
    segment_normals(X, own, other, s, inside, point, normal)
    any_near = False
    for k in range(n):
        o = par_at[k]
        par[o + 2], par[o + 3] = s[k], 1.0 if inside[k] else 0.0
        for c in range(3):
            par[o + 4 + c] = point[k, c]
            par[o + 7 + c] = normal[k, c]
        changed[k] = near[k] or force_on[index[k]]
        force_on[index[k]] = near[k]
        any_near = any_near or near[k]
    return any_near
