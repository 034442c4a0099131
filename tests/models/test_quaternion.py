"""models.quaternion against scipy's Rotation (scipy is scalar-last: x, y, z, w)."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from fg_engine.compiled import python_entry
from models import quaternion as quat


def to_scipy(q):
    return Rotation.from_quat(np.roll(q, -1, axis=-1))


def from_scipy(r):
    return np.roll(r.as_quat(), 1, axis=-1)


def same_rotation(p, q):
    return np.minimum(np.abs(p - q).max(-1), np.abs(p + q).max(-1))


RNG = np.random.default_rng(11)
P = quat.normalize(RNG.normal(size=(50, 4)))
Q = quat.normalize(RNG.normal(size=(50, 4)))
V = RNG.normal(size=(50, 3))


def test_multiply_is_rotation_composition():
    assert same_rotation(quat.multiply(P, Q), from_scipy(to_scipy(P) * to_scipy(Q))).max() < 1e-12


def test_rotate_and_matrix():
    np.testing.assert_allclose(quat.rotate(P, V), to_scipy(P).apply(V), atol=1e-12)
    np.testing.assert_allclose(quat.to_matrix(P), to_scipy(P).as_matrix(), atol=1e-12)


def test_conjugate_is_inverse():
    assert same_rotation(quat.conjugate(P), from_scipy(to_scipy(P).inv())).max() < 1e-12


def test_axis_angle_and_angle_between():
    axes = V / np.linalg.norm(V, axis=1, keepdims=True)
    angles = RNG.uniform(-np.pi, np.pi, 50)
    assert same_rotation(quat.from_axis_angle(axes, angles), from_scipy(Rotation.from_rotvec(axes * angles[:, None]))).max() < 1e-12
    expected = (to_scipy(P).inv() * to_scipy(Q)).magnitude()
    np.testing.assert_allclose(quat.angle_between(P, Q), expected, atol=1e-7)
    np.testing.assert_allclose(quat.angle_between(P, -P), 0.0, atol=1e-7)     # q and -q: one rotation


def test_from_yaw_is_the_rotation_about_world_z():
    yaws = RNG.uniform(-7, 7, 50)
    assert same_rotation(quat.from_yaw(yaws), from_scipy(Rotation.from_euler("z", yaws[:, None]))).max() < 1e-12


def test_the_compiled_product_and_rotation_equal_the_numpy_forms():
    """multiply_compiled and rotate_compiled (the fused kernels' scalar forms: the same functions
    through numba) give multiply's and rotate's numbers, which the tests above check against scipy."""
    multiply, rotate = python_entry(quat.multiply_compiled), python_entry(quat.rotate_compiled)
    for p, q, v in zip(P, Q, V):
        np.testing.assert_array_equal(multiply(*p, *q), quat.multiply(p, q))
        np.testing.assert_array_equal(rotate(*p, *v), quat.rotate(p, v))


def test_product_matrices_and_derivatives():
    """L(p) q = R(q) p = p * q; d rotate / d(q, v) and d q_axis / d angle against central differences."""
    for p, q, v in zip(P[:10], Q[:10], V[:10]):
        np.testing.assert_allclose(quat.left_matrix(p) @ q, quat.multiply(p, q), atol=1e-15)
        np.testing.assert_allclose(quat.right_matrix(q) @ p, quat.multiply(p, q), atol=1e-15)
        d_q, d_v = quat.rotate_jacobians(q, v)
        h = 1e-6
        for k in range(4):
            e = np.eye(4)[k] * h
            np.testing.assert_allclose(d_q[:, k], (quat.rotate(q + e, v) - quat.rotate(q - e, v)) / (2 * h), atol=1e-8)
        for k in range(3):
            e = np.eye(3)[k] * h
            np.testing.assert_allclose(d_v[:, k], (quat.rotate(q, v + e) - quat.rotate(q, v - e)) / (2 * h), atol=1e-8)
        axis, angle = v / np.linalg.norm(v), float(RNG.uniform(-3, 3))
        numeric = (quat.from_axis_angle(axis, angle + h) - quat.from_axis_angle(axis, angle - h)) / (2 * h)
        np.testing.assert_allclose(quat.axis_angle_derivative(axis, angle), numeric, atol=1e-8)
