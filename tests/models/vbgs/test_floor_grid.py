"""The map's floor projection against a brute-force oracle: dense samples of each ellipsoid
clipped to the height band, binned into the same cells."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine.exponential import PlugInMixture
from models.occupancy import GridError
from models.vbgs.floor import floor_grid


def _mixture(means, covariances, counts):
    k = len(means)
    return PlugInMixture(np.full(k, 1.0 / k), np.asarray(means, float), np.asarray(covariances, float),
                         np.full((k, 3), 0.5), 0.01, np.asarray(counts, float))


def _brute_force(means, covariances, origin, shape, resolution, band, factor, rng):
    """Cells whose centre column meets an ellipsoid inside the band, by sampling each column."""
    occupied = np.zeros(shape, dtype=bool)
    iy, ix = np.indices(shape)
    centres = np.stack([origin[0] + (ix + 0.5) * resolution, origin[1] + (iy + 0.5) * resolution], axis=-1)
    heights = np.linspace(band[0], band[1], 3000)
    for mean, cov in zip(means, covariances):
        precision = np.linalg.inv(cov)
        xyz = np.concatenate([np.broadcast_to(centres[..., None, :], shape + (len(heights), 2)),
                              np.broadcast_to(heights[:, None], shape + (len(heights), 1))], axis=-1) - mean
        inside = np.einsum("...i,ij,...j->...", xyz, precision, xyz) <= factor ** 2
        occupied |= inside.any(axis=-1)
    return occupied


def test_projection_matches_sampled_columns():
    rng = np.random.default_rng(0)
    rotations = np.linalg.qr(rng.normal(size=(5, 3, 3)))[0]
    variances = rng.uniform(0.05, 0.3, size=(5, 3)) ** 2
    covariances = np.einsum("kij,kj,klj->kil", rotations, variances, rotations)
    means = np.column_stack([rng.uniform(0.3, 1.7, 5), rng.uniform(0.3, 1.2, 5), [0.0, 0.5, 1.0, 1.8, 2.3]])
    origin, shape, resolution, band = (0.0, 0.0), (30, 40), 0.05, (0.05, 1.5)
    grid = floor_grid(_mixture(means, covariances, [10] * 5), origin, shape, resolution, band, factor=2.0)
    oracle = _brute_force(means, covariances, origin, shape, resolution, band, 2.0, rng)
    # the sampled oracle resolves heights to 0.5 mm: cells may differ only where an ellipsoid just grazes a band edge
    assert (grid.occupied != oracle).sum() <= 2
    assert grid.occupied.sum() > 50


def test_components_outside_the_band_or_with_few_points_are_not_obstacles():
    cov = np.eye(3) * 0.01
    means = [[0.5, 0.5, 2.5], [1.0, 1.0, 0.7]]
    grid = floor_grid(_mixture(means, [cov, cov], [100, 2]), (0.0, 0.0), (40, 40), 0.05, factor=2.0, min_count=5)
    assert not grid.occupied.any()
    grid = floor_grid(_mixture(means, [cov, cov], [100, 100]), (0.0, 0.0), (40, 40), 0.05, factor=2.0)
    assert grid.occupied[20, 20] and not grid.occupied[10, 10]


def test_a_component_smaller_than_a_cell_marks_the_cell_under_its_mean():
    grid = floor_grid(_mixture([[0.512, 0.512, 0.5]], [np.eye(3) * 1e-6], [50]), (0.0, 0.0), (20, 20), 0.05)
    assert grid.occupied.sum() == 1 and grid.occupied[10, 10]


def test_rejects_an_empty_band():
    with pytest.raises(GridError, match="band"):
        floor_grid(_mixture([[0, 0, 0]], [np.eye(3)], [10]), (0, 0), (2, 2), 0.05, band=(1.0, 0.5))
