import numpy as np
import pytest

from models.obstacles import SphereObstacles


def test_nearest_sphere_surface_distance_and_point():
    spheres = SphereObstacles(np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]]), np.array([1.0, 0.5]))
    distance, closest = spheres.nearest(np.array([[0.0, 2.0, 0.0], [3.0, 0.0, 2.0], [0.5, 0.0, 0.0]]))
    np.testing.assert_allclose(distance, [1.0, 1.5, 0.0])  # inside a sphere counts as distance 0
    np.testing.assert_allclose(closest[0], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(closest[1], [3.0, 0.0, 0.5])


def test_no_obstacles_gives_inf_and_nan_rows():
    distance, closest = SphereObstacles(np.zeros((0, 3)), np.zeros(0)).nearest(np.ones((2, 3)))
    assert np.isinf(distance).all() and np.isnan(closest).all()


def test_bad_spheres_are_rejected():
    with pytest.raises(ValueError, match="2 centres but 1 radii"):
        SphereObstacles(np.zeros((2, 3)), np.ones(1))
    with pytest.raises(ValueError, match="radii"):
        SphereObstacles(np.zeros((1, 3)), -np.ones(1))
