"""The map's obstacle query: spheres against models.obstacles.SphereObstacles (exact), general
ellipsoids against a constrained minimisation (scipy SLSQP) and the brute-force minimum over them."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from fg_engine.exponential import GaussianMixtureMap, MixturePrior, NearestComponents, StreamingCAVI
from models.obstacles import SphereObstacles
from models.vbgs.ellipsoids import EllipsoidObstacles, ObstacleMapError


def _random_covariances(rng, m):
    rotations = np.linalg.qr(rng.normal(size=(m, 3, 3)))[0]
    variances = rng.uniform(0.02, 0.3, size=(m, 3)) ** 2
    return np.einsum("kij,kj,klj->kil", rotations, variances, rotations)


def test_isotropic_ellipsoids_are_the_spheres_of_twice_sigma():
    rng = np.random.default_rng(0)
    centres, sigma = rng.uniform(-1, 1, (15, 3)), rng.uniform(0.05, 0.2, 15)
    points = rng.uniform(-1.5, 1.5, (300, 3))
    ours = EllipsoidObstacles(centres, sigma[:, None, None] ** 2 * np.eye(3)).nearest(points)
    spheres = SphereObstacles(centres, 2 * sigma).nearest(points)
    outside = spheres[0] > 0
    np.testing.assert_allclose(ours[0], spheres[0], atol=1e-9)
    np.testing.assert_allclose(ours[1][outside], spheres[1][outside], atol=1e-9)


@pytest.mark.parametrize("factor", [1.0, 2.5])
def test_distance_to_general_ellipsoids_matches_constrained_minimisation(factor):
    rng = np.random.default_rng(int(factor))
    means, covariances = rng.uniform(-1, 1, (4, 3)), _random_covariances(rng, 4)
    obstacles = EllipsoidObstacles(means, covariances, factor=factor)
    points = rng.uniform(-2, 2, (8, 3))
    distance, closest = obstacles.nearest(points)
    for point, d, c in zip(points, distance, closest):
        best = np.inf
        for mean, cov in zip(means, covariances):
            precision = np.linalg.inv(cov)
            if (point - mean) @ precision @ (point - mean) <= factor ** 2:
                best = 0.0
                continue
            constraint = {"type": "eq", "fun": lambda x: (x - mean) @ precision @ (x - mean) - factor ** 2}
            starts = [mean + factor * np.linalg.cholesky(cov) @ v for v in np.vstack([np.eye(3), -np.eye(3)])]
            found = min(minimize(lambda x: np.sum((x - point) ** 2), s, constraints=[constraint], method="SLSQP",
                                 options={"ftol": 1e-12, "maxiter": 200}).fun for s in starts)
            best = min(best, np.sqrt(found))
        assert d == pytest.approx(best, abs=1e-5)
        if d > 0:
            assert np.linalg.norm(c - point) == pytest.approx(d, abs=1e-9)
            surface = [(c - m) @ np.linalg.inv(v) @ (c - m) for m, v in zip(means, covariances)]
            assert min(abs(np.array(surface) - factor ** 2)) < 1e-6


def test_points_inside_get_distance_zero_and_a_surface_point():
    obstacles = EllipsoidObstacles(np.zeros((1, 3)), np.diag([0.04, 0.01, 0.09])[None])
    distance, closest = obstacles.nearest(np.array([[0.05, 0.0, 0.0]]))
    assert distance[0] == 0.0
    assert closest[0] @ np.linalg.inv(np.diag([0.04, 0.01, 0.09])) @ closest[0] == pytest.approx(4.0)
    # from (0.05, 0, 0) the nearest surface point is off the shortest axis (y, semi-axis 0.2):
    # closer than the x or z surfaces (0.35 and 0.6 away), at most 0.2 away
    gap = np.linalg.norm(closest[0] - [0.05, 0.0, 0.0])
    assert abs(closest[0][1]) > 0.19 and gap <= 0.2 + 1e-12


def test_an_empty_map_answers_no_obstacle():
    distance, closest = EllipsoidObstacles(np.zeros((0, 3)), np.zeros((0, 3, 3))).nearest(np.zeros((2, 3)))
    assert np.isinf(distance).all() and np.isnan(closest).all()


def test_from_mixture_keeps_components_with_points():
    rng = np.random.default_rng(4)
    blob = np.hstack([rng.normal(scale=0.05, size=(400, 3)) + [1.0, 0, 0.5], np.full((400, 3), 0.5)])
    mixture = GaussianMixtureMap("m", components=20, prior=MixturePrior(covariance=np.eye(3) * 0.01))
    StreamingCAVI(NearestComponents(8)).update(mixture, blob)
    obstacles = EllipsoidObstacles.from_mixture(mixture.plug_in(), min_count=5.0)
    assert 0 < len(obstacles.means) <= mixture.in_use.sum()
    distance, _ = obstacles.nearest(np.array([[1.0, 0.0, 0.5], [3.0, 0.0, 0.5]]))
    assert distance[0] == 0.0 and 1.5 < distance[1] < 2.0


def test_rejects_bad_input():
    with pytest.raises(ObstacleMapError, match="factor"):
        EllipsoidObstacles(np.zeros((1, 3)), np.eye(3)[None], factor=0.0)
    with pytest.raises(ObstacleMapError, match="positive definite"):
        EllipsoidObstacles(np.zeros((1, 3)), np.zeros((1, 3, 3)))


def test_without_near_drops_exactly_the_ellipsoids_within_the_clearance_of_a_target():
    """A flat table-top component whose mean is 0.3 m from the grasp point but whose surface is
    3 cm below it is dropped; the oracle is each ellipsoid's own exact distance (nearest())."""
    rng = np.random.default_rng(4)
    means = np.vstack([[0.3, 0.0, 0.0], rng.uniform(-1, 1, (40, 3))])
    covariances = np.vstack([np.diag([0.2, 0.1, 0.001]) ** 2 * np.ones((1, 3, 3)), _random_covariances(rng, 40)])
    obstacles = EllipsoidObstacles(means, covariances)
    targets = np.array([[0.2, 0.0, 0.032], [0.9, -0.4, 0.5]])
    clearance = 0.15
    kept = obstacles.without_near(targets, clearance)
    single = [EllipsoidObstacles(m[None], c[None]).nearest(targets)[0].min() for m, c in zip(means, covariances)]
    expected = np.array(single) > clearance
    assert not expected[0] and 5 < expected.sum() < 40         # the table top goes; some of the rest stay
    np.testing.assert_array_equal(kept.means, means[expected])
    np.testing.assert_array_equal(kept.covariances, covariances[expected])
    with pytest.raises(ObstacleMapError, match="clearance"):
        obstacles.without_near(targets, -0.1)
