"""Fused numba kernels of the mixture: the E-step with its statistics, the seeding pass, the
plug-in density. One pass over the points each; no (points x components) array is formed.

Component arrays: means (K, 3), precisions (K, 3, 3) (symmetric), log_consts (K,), colour_means
(K, 3). Candidates (1 or n, k) int: the components each point is compared with (-1 = none; one row
is shared by all points).
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import kernel


@kernel(inline="always")
def _quadratic(p, c, d0, d1, d2):
    return (p[c, 0, 0] * d0 * d0 + p[c, 1, 1] * d1 * d1 + p[c, 2, 2] * d2 * d2
            + 2.0 * (p[c, 0, 1] * d0 * d1 + p[c, 0, 2] * d0 * d2 + p[c, 1, 2] * d1 * d2))


@kernel
def assign_and_accumulate(points, candidates, means, precisions, log_consts, colour_means, colour_precision,
                          counts, sum_x, sum_xx, sum_c, sum_cc, sum_r_log_r, best_mahalanobis, weight=1.0):
    """E-step: r_nk = softmax_k(rho_nk) over each point's candidates, added into the statistics
    (counts ... sum_r_log_r) times `weight` (-1 takes a pass back). points (n, 6). best_mahalanobis
    (n,) receives min_k (x - m_k)^T P_k (x - m_k) over the candidates (inf when a point has none)."""
    n = points.shape[0]
    shared = candidates.shape[0] == 1
    k = candidates.shape[1]
    rho = np.empty(k)
    for i in range(n):
        row = 0 if shared else i
        x0, x1, x2 = points[i, 0], points[i, 1], points[i, 2]
        c0, c1, c2 = points[i, 3], points[i, 4], points[i, 5]
        best, top = np.inf, -np.inf
        for j in range(k):
            c = candidates[row, j]
            if c < 0:
                rho[j] = -np.inf
                continue
            q = _quadratic(precisions, c, x0 - means[c, 0], x1 - means[c, 1], x2 - means[c, 2])
            e0, e1, e2 = c0 - colour_means[c, 0], c1 - colour_means[c, 1], c2 - colour_means[c, 2]
            rho[j] = log_consts[c] - 0.5 * q - 0.5 * colour_precision * (e0 * e0 + e1 * e1 + e2 * e2)
            best = min(best, q)
            top = max(top, rho[j])
        best_mahalanobis[i] = best
        if top == -np.inf:
            continue
        total = 0.0
        for j in range(k):
            if rho[j] > -np.inf:
                total += np.exp(rho[j] - top)
        log_total = np.log(total) + top
        for j in range(k):
            c = candidates[row, j]
            if c < 0:
                continue
            log_r = rho[j] - log_total
            r = np.exp(log_r)
            if r == 0.0:
                continue
            sum_r_log_r[c] += weight * r * log_r
            r *= weight
            counts[c] += r
            sum_x[c, 0] += r * x0
            sum_x[c, 1] += r * x1
            sum_x[c, 2] += r * x2
            sum_xx[c, 0, 0] += r * x0 * x0
            sum_xx[c, 1, 1] += r * x1 * x1
            sum_xx[c, 2, 2] += r * x2 * x2
            sum_xx[c, 0, 1] += r * x0 * x1
            sum_xx[c, 0, 2] += r * x0 * x2
            sum_xx[c, 1, 2] += r * x1 * x2
            sum_c[c, 0] += r * c0
            sum_c[c, 1] += r * c1
            sum_c[c, 2] += r * c2
            sum_cc[c] += r * (c0 * c0 + c1 * c1 + c2 * c2)
    for c in range(sum_xx.shape[0]):
        sum_xx[c, 1, 0] = sum_xx[c, 0, 1]
        sum_xx[c, 2, 0] = sum_xx[c, 0, 2]
        sum_xx[c, 2, 1] = sum_xx[c, 1, 2]


@kernel
def choose_seeds(xyz, order, best_mahalanobis, threshold, seed_precision, max_seeds):
    """Indices of the points to seed new components on: walk `order` (a random permutation of
    candidate points), seed on every point still farther than `threshold` (squared Mahalanobis)
    from every component, where a new seed counts as a component of precision `seed_precision`
    (3, 3). At most `max_seeds`."""
    distance = best_mahalanobis.copy()
    seeds = np.empty(min(max_seeds, order.shape[0]), dtype=np.int64)
    p = seed_precision.reshape(1, 3, 3)
    count = 0
    for a in range(order.shape[0]):
        if count >= seeds.shape[0]:
            break
        i = order[a]
        if distance[i] <= threshold:
            continue
        seeds[count] = i
        count += 1
        for b in range(a + 1, order.shape[0]):
            j = order[b]
            if distance[j] > threshold:
                q = _quadratic(p, 0, xyz[j, 0] - xyz[i, 0], xyz[j, 1] - xyz[i, 1], xyz[j, 2] - xyz[i, 2])
                distance[j] = min(distance[j], q)
    return seeds[:count]


@kernel
def log_mixture_density(points, means, precisions, log_consts, colour_means, colour_precision, use_colour):
    """ln sum_k exp(log_consts_k - 1/2 quadratic_k(x) [- tau/2 |c - a_k|^2]) per point, (n,).
    With plug-in parameters and log_consts = ln w_k - 1/2 ln|2 pi Sigma_k| [+ colour normaliser]
    this is the mixture's log density."""
    n, k = points.shape[0], means.shape[0]
    out = np.empty(n)
    rho = np.empty(k)
    for i in range(n):
        top = -np.inf
        for c in range(k):
            q = _quadratic(precisions, c, points[i, 0] - means[c, 0], points[i, 1] - means[c, 1], points[i, 2] - means[c, 2])
            value = log_consts[c] - 0.5 * q
            if use_colour:
                e0 = points[i, 3] - colour_means[c, 0]
                e1 = points[i, 4] - colour_means[c, 1]
                e2 = points[i, 5] - colour_means[c, 2]
                value -= 0.5 * colour_precision * (e0 * e0 + e1 * e1 + e2 * e2)
            rho[c] = value
            top = max(top, value)
        total = 0.0
        for c in range(k):
            total += np.exp(rho[c] - top)
        out[i] = np.log(total) + top
    return out
