"""The per-cell k-nearest search against brute force (every distance, stable sort), the seeds'
reach test against a KD-tree's bounded query, and the map's search against cKDTree bit for bit."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fg_engine.exponential import NearestComponents
from fg_engine.exponential.cell_nearest import cell_k_nearest
from models.vbgs import TreeNearestComponents


def _scene(rng, m=400, n=3000):
    """Surface-like centres (two walls and a floor) and points near them, inside and far outside."""
    walls = np.vstack([np.column_stack([rng.uniform(0, 4, m // 2), np.zeros(m // 2), rng.uniform(0, 2, m // 2)]),
                       np.column_stack([rng.uniform(0, 4, m // 4), rng.uniform(0, 3, m // 4), np.zeros(m // 4)]),
                       np.column_stack([np.zeros(m // 4), rng.uniform(0, 3, m // 4), rng.uniform(0, 2, m // 4)])])
    centres = walls + rng.normal(scale=0.01, size=walls.shape)
    near = centres[rng.integers(0, len(centres), n)] + rng.normal(scale=0.08, size=(n, 3))
    far = rng.uniform([7, -1, 0], [12, 4, 2], (n // 10, 3))                      # a room the map has not seen
    return centres, np.vstack([near, far, rng.uniform(-1, 5, (n // 10, 3))])


def _brute(centres, queries, k):
    d = ((centres[None, :, 0] - queries[:, None, 0]) ** 2 + (centres[None, :, 1] - queries[:, None, 1]) ** 2
         + (centres[None, :, 2] - queries[:, None, 2]) ** 2)
    order = np.argsort(d, axis=1, kind="stable")
    return order[:, :k], np.take_along_axis(d, order[:, :k + 1], axis=1)


@pytest.mark.parametrize("k, cell", [(16, 0.3), (4, 0.1), (1, 0.5), (16, 2.0)])
def test_cell_search_finds_the_k_nearest_in_order(k, cell):
    rng = np.random.default_rng(k)
    centres, queries = _scene(rng)
    got, tied = cell_k_nearest(centres, queries, k, cell)
    expected, distances = _brute(centres, queries, k)
    assert not tied.any()                                          # random reals: no exact ties
    np.testing.assert_array_equal(got, expected)
    assert distances[:, -1].max() > 5.0                            # far points were asked


def test_exact_ties_are_flagged():
    lattice = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0), [0.0]), axis=-1).reshape(-1, 3) * 0.1
    queries = np.array([[0.25, 0.25, 0.3], [0.2, 0.2, 0.1], [0.213, 0.247, 0.05], [0.05, 0.05, 0.0]])
    got, tied = cell_k_nearest(lattice, queries, 3)
    _, distances = _brute(lattice, queries, 3)
    assert tied.tolist() == [bool((np.diff(row) == 0).any()) for row in distances] == [True, True, False, True]
    np.testing.assert_array_equal(got[2], _brute(lattice, queries, 3)[0][2])


def test_the_maps_search_is_the_kd_tree_bit_for_bit_ties_included():
    rng = np.random.default_rng(2)
    centres, queries = _scene(rng)
    centres = np.vstack([centres, centres[:20]])                    # duplicated means: exact ties
    queries = np.vstack([queries, centres[:20] + 0.01])
    ids = np.arange(len(centres)) + 100
    _, expected = cKDTree(centres).query(queries, k=16, workers=1)
    np.testing.assert_array_equal(TreeNearestComponents(16).candidates(centres, ids, queries), ids[expected])
    assert cell_k_nearest(centres, queries, 16)[1].sum() >= 20


def test_the_seeds_reach_is_the_bounded_kd_tree_query():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 3, (5000, 3))
    for m in (1, 7, 120):
        seeds = rng.uniform(0, 3, (m, 3))
        distance, _ = cKDTree(seeds).query(points, k=1, distance_upper_bound=0.3, workers=1)
        got = NearestComponents().affected(seeds, points, 0.3)
        np.testing.assert_array_equal(got, np.isfinite(distance))
        assert 0 < got.sum() < len(points)
