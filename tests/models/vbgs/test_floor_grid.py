"""The map's floor projection: the box minimum against scipy's bounded minimiser, and the grid
against an oracle that minimises each ellipsoid's quadratic over each cell's column (L-BFGS-B)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from fg_engine.exponential import PlugInMixture
from models.occupancy import GridError
from models.vbgs.floor import box_minimum, floor_grid


def _mixture(means, covariances, counts):
    k = len(means)
    return PlugInMixture(np.full(k, 1.0 / k), np.asarray(means, float), np.asarray(covariances, float),
                         np.full((k, 3), 0.5), 0.01, np.asarray(counts, float))


def _random_covariances(rng, k, low=0.01, high=0.3):
    rotations = np.linalg.qr(rng.normal(size=(k, 3, 3)))[0]
    variances = rng.uniform(low, high, size=(k, 3)) ** 2
    return np.einsum("kij,kj,klj->kil", rotations, variances, rotations)


def _scipy_box_minimum(mean, precision, lo, hi):
    start = np.clip(mean, lo, hi)
    result = minimize(lambda p: (p - mean) @ precision @ (p - mean), start, jac=lambda p: 2 * precision @ (p - mean),
                      method="L-BFGS-B", bounds=list(zip(lo, hi)), options={"ftol": 1e-15, "gtol": 1e-12})
    return result.fun


def _random_boxes(rng, count):
    """(mean, precision, lo, hi) of `count` random Gaussians and boxes."""
    for covariance in _random_covariances(rng, count, 0.005, 0.5):
        mean = rng.uniform(-1, 1, 3)
        lo = rng.uniform(-1, 1, 3)
        yield mean, np.linalg.inv(covariance), lo, lo + rng.uniform(0.01, 0.5, 3)


def test_box_minimum_matches_scipy():
    for mean, precision, lo, hi in _random_boxes(np.random.default_rng(0), 40):
        assert box_minimum(mean, precision, lo, hi) == pytest.approx(_scipy_box_minimum(mean, precision, lo, hi),
                                                                     rel=1e-6, abs=1e-9)


def test_projection_matches_per_cell_minimisation():
    rng = np.random.default_rng(1)
    covariances = _random_covariances(rng, 5, 0.02, 0.3)
    covariances[0] = np.diag([0.002, 0.3, 0.2]) ** 2                    # a thin wall patch, thinner than a cell
    means = np.column_stack([rng.uniform(0.3, 1.7, 5), rng.uniform(0.3, 1.2, 5), [0.5, 0.0, 1.0, 1.8, 2.3]])
    origin, shape, resolution, band, factor = (0.0, 0.0), (30, 40), 0.05, (0.05, 1.5), 2.0
    grid = floor_grid(_mixture(means, covariances, [10] * 5), origin, shape, resolution, band, factor)
    oracle = np.zeros(shape, dtype=bool)
    for mean, cov in zip(means, covariances):
        precision = np.linalg.inv(cov)
        reach = factor * np.sqrt(np.diag(cov))                          # the ellipsoid's bounding box
        xs = np.arange(shape[1])[(np.arange(shape[1]) + 1) * resolution >= mean[0] - reach[0]]
        ys = np.arange(shape[0])[(np.arange(shape[0]) + 1) * resolution >= mean[1] - reach[1]]
        for iy in ys[ys * resolution <= mean[1] + reach[1]]:
            for ix in xs[xs * resolution <= mean[0] + reach[0]]:
                lo = np.array([origin[0] + ix * resolution, origin[1] + iy * resolution, band[0]])
                value = _scipy_box_minimum(mean, precision, lo, lo + [resolution, resolution, band[1] - band[0]])
                oracle[iy, ix] |= value <= factor ** 2
    assert (grid.occupied == oracle).all()
    assert grid.occupied.sum() > 50
    assert grid.occupied[:, int(means[0, 0] / resolution)].sum() >= 10   # the thin patch still occupies its cells


def test_components_outside_the_band_or_with_few_points_are_not_obstacles():
    cov = np.eye(3) * 0.01
    means = [[0.5, 0.5, 2.5], [1.0, 1.0, 0.7]]
    grid = floor_grid(_mixture(means, [cov, cov], [100, 2]), (0.0, 0.0), (40, 40), 0.05, factor=2.0, min_count=5)
    assert not grid.occupied.any()
    grid = floor_grid(_mixture(means, [cov, cov], [100, 100]), (0.0, 0.0), (40, 40), 0.05, factor=2.0)
    assert grid.occupied[20, 20] and not grid.occupied[10, 10]


def test_a_component_smaller_than_a_cell_marks_its_cell():
    grid = floor_grid(_mixture([[0.512, 0.512, 0.5]], [np.eye(3) * 1e-6], [50]), (0.0, 0.0), (20, 20), 0.05)
    assert grid.occupied.sum() == 1 and grid.occupied[10, 10]


def test_rejects_an_empty_band():
    with pytest.raises(GridError, match="band"):
        floor_grid(_mixture([[0, 0, 0]], [np.eye(3)], [10]), (0, 0), (2, 2), 0.05, band=(1.0, 0.5))


def _enumerated_box_minimum(mean, precision, lo, hi):
    """The box minimum by its definition: every face, edge, corner and the inside, each piece's
    unconstrained minimiser solved with numpy and kept when it lies on the piece."""
    best = np.inf
    for state in np.ndindex(3, 3, 3):                      # per coordinate: 0 free, 1 at lo, 2 at hi
        state = np.array(state)
        free = state == 0
        p = np.where(state == 1, lo, hi).astype(float)
        if free.any():
            fixed = ~free
            rhs = -precision[np.ix_(free, fixed)] @ (p[fixed] - mean[fixed])
            p[free] = mean[free] + np.linalg.solve(precision[np.ix_(free, free)], rhs)
            if (p[free] < lo[free]).any() or (p[free] > hi[free]).any():
                continue
        best = min(best, (p - mean) @ precision @ (p - mean))
    return best


def test_box_minimum_and_its_early_stop_match_the_enumeration_on_random_boxes():
    from models.vbgs.floor import _box_minimum

    for mean, precision, lo, hi in _random_boxes(np.random.default_rng(4), 200):
        expected = _enumerated_box_minimum(mean, precision, lo, hi)
        assert box_minimum(mean, precision, lo, hi) == pytest.approx(expected, rel=1e-12, abs=1e-12)
        for stop in (0.5 * expected, 4.0, 2.0 * expected + 1e-9):
            assert (_box_minimum(mean, precision, lo, hi, stop) <= stop) == (expected <= stop)


def test_the_grid_matches_the_enumeration_cell_by_cell_for_many_components():
    rng = np.random.default_rng(5)
    k = 30
    covariances = _random_covariances(rng, k, 0.01, 0.25)
    means = np.column_stack([rng.uniform(0.0, 2.0, k), rng.uniform(0.0, 1.5, k), rng.uniform(-0.3, 1.9, k)])
    origin, shape, resolution, band, factor = (0.1, -0.05), (32, 40), 0.05, (0.05, 1.5), 2.0
    grid = floor_grid(_mixture(means, covariances, [10] * k), origin, shape, resolution, band, factor)
    oracle = np.zeros(shape, dtype=bool)
    for mean, cov in zip(means, covariances):
        precision = np.linalg.inv(cov)
        reach = factor * np.sqrt(np.diag(cov))                          # the ellipsoid's bounding box
        for iy, ix in np.ndindex(*shape):
            lo = np.array([origin[0] + ix * resolution, origin[1] + iy * resolution, band[0]])
            if (lo[:2] > mean[:2] + reach[:2]).any() or (lo[:2] + resolution < mean[:2] - reach[:2]).any():
                continue
            hi = lo + [resolution, resolution, band[1] - band[0]]
            oracle[iy, ix] |= _enumerated_box_minimum(mean, precision, lo, hi) <= factor ** 2
    assert (grid.occupied == oracle).all()
    assert 100 < grid.occupied.sum() < grid.occupied.size
