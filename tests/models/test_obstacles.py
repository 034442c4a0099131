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


def test_oriented_boxes_against_a_dense_surface_sampling():
    """Distance and closest point of oriented boxes against the nearest of 60^2 samples per face
    (tolerance: the sample spacing); points inside report distance 0 and a surface point."""
    from scipy.spatial.transform import Rotation

    from models.obstacles import BoxObstacles
    rng = np.random.default_rng(4)
    centres, halves = np.array([[0.0, 0.0, 0.5], [2.0, 1.0, 0.3]]), np.array([[0.4, 0.2, 0.5], [0.3, 0.6, 0.3]])
    rotations = Rotation.from_euler("xyz", [[0.1, -0.2, 0.7], [0.0, 0.3, -1.1]]).as_matrix()
    boxes = BoxObstacles(centres, halves, rotations)
    grid = np.linspace(-1, 1, 60)
    u, v = [a.ravel() for a in np.meshgrid(grid, grid)]
    samples = []
    for c, h, r in zip(centres, halves, rotations):
        for axis in range(3):
            for sign in (-1.0, 1.0):
                face = np.zeros((len(u), 3))
                others = [a for a in range(3) if a != axis]
                face[:, axis], face[:, others[0]], face[:, others[1]] = sign, u, v
                samples.append(c + (face * h) @ r.T)
    samples = np.vstack(samples)
    points = np.vstack([rng.uniform([-1.5, -1.5, -0.5], [3.5, 2.5, 1.5], size=(40, 3)), centres + 0.05])
    distance, closest = boxes.nearest(points)
    spacing = 2 * halves.max() / 59
    for p, d, c in zip(points, distance, closest):
        oracle = np.min(np.linalg.norm(samples - p, axis=1))
        inside = any(np.all(np.abs(r.T @ (p - ctr)) <= h) for ctr, h, r in zip(centres, halves, rotations))
        if inside:
            assert d == 0.0 and abs(np.linalg.norm(c - p) - oracle) < spacing
        else:
            assert abs(d - oracle) < spacing and abs(np.linalg.norm(c - p) - d) < 1e-9
    empty = BoxObstacles(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))
    assert np.isinf(empty.nearest(np.ones((2, 3)))[0]).all()
