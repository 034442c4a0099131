"""Closed-form derivatives of the quaternion operations used by the kinematic generative model.

Quaternions w-x-y-z (as models.quaternion). For the Hamilton product p * q = L(p) q = R(q) p,
with L, R (4, 4). For rotate(q, v) = v + 2 w (u x v) + 2 u x (u x v) (q = [w, u]), the exact
derivatives of that polynomial (valid off the unit sphere too, so finite differences agree).
"""
from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """[v]_x (3, 3) with [v]_x w = v x w."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def left_matrix(p: np.ndarray) -> np.ndarray:
    """L(p) (4, 4): p * q = L(p) q."""
    w, x, y, z = p
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


def right_matrix(q: np.ndarray) -> np.ndarray:
    """R(q) (4, 4): p * q = R(q) p."""
    w, x, y, z = q
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


def rotate_jacobians(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """d rotate(q, v) / dq (3, 4) and d rotate(q, v) / dv (3, 3)."""
    w, u = q[0], q[1:]
    uv = np.cross(u, v)
    d_dw = 2.0 * uv
    d_du = -2.0 * w * skew(v) - 2.0 * skew(uv) - 2.0 * skew(u) @ skew(v)
    d_dv = np.eye(3) + 2.0 * w * skew(u) + 2.0 * skew(u) @ skew(u)
    return np.column_stack([d_dw, d_du]), d_dv


def axis_angle_derivative(axis: np.ndarray, angle: float) -> np.ndarray:
    """d/dangle of [cos(angle/2), sin(angle/2) axis], shape (4,)."""
    half = 0.5 * angle
    return 0.5 * np.concatenate([[-np.sin(half)], np.cos(half) * axis])
