"""Unit-quaternion helpers, w-x-y-z order as MuJoCo.

Every function takes arrays of shape (..., 4) (and (..., 3) for vectors) and broadcasts, so the
same code serves one link or a whole chain at once (the closed-form derivatives at the end take
single quaternions). This is the project's one quaternion module: the product and the rotation
are each written once, by components (`_product`, `_rotated`), and serve numpy (`multiply`,
`rotate`) and, compiled on scalars, the fused plan's numba kernels (`multiply_compiled`,
`rotate_compiled`), as fg_engine.angles serves both with one wrap.
"""
from __future__ import annotations

import numpy as np

from fg_engine.compiled import helper

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
Z_AXIS = np.array([0.0, 0.0, 1.0])


def _product(pw, px, py, pz, qw, qx, qy, qz):
    """The Hamilton product p * q by components (numpy arrays or scalars)."""
    return (pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw)


def _rotated(qw, qx, qy, qz, vx, vy, vz):
    """v rotated by the unit q = [w, u], by components: v + 2 w (u x v) + 2 u x (u x v) (the expanded
    sandwich product, without building [0, v])."""
    cx, cy, cz = qy * vz - qz * vy, qz * vx - qx * vz, qx * vy - qy * vx
    dx, dy, dz = qy * cz - qz * cy, qz * cx - qx * cz, qx * cy - qy * cx
    return vx + 2.0 * (qw * cx + dx), vy + 2.0 * (qw * cy + dy), vz + 2.0 * (qw * cz + dz)


#: the same two functions compiled, on scalars (tuples in and out: no heap arrays in a kernel)
multiply_compiled = helper(_product)
rotate_compiled = helper(_rotated)


def _components(x: np.ndarray) -> np.ndarray:
    return np.moveaxis(np.asarray(x, float), -1, 0)


def multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product p * q, shapes (..., 4)."""
    return np.stack(_product(*_components(p), *_components(q)), axis=-1)


def conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate [w, -x, -y, -z], shape (..., 4)."""
    q = np.asarray(q, float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Im(q * [0, v] * conj(q)) for a unit q, shapes (..., 4) and (..., 3) -> (..., 3)."""
    return np.stack(_rotated(*_components(q), *_components(v)), axis=-1)


def from_axis_angle(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotation by `angle` (radians, shape (...)) about the unit `axis` (shape (..., 3))."""
    half = 0.5 * np.asarray(angle, float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * np.asarray(axis, float)], axis=-1)


def from_yaw(yaw: np.ndarray | float) -> np.ndarray:
    """Rotation by `yaw` (radians, shape (...)) about the world z axis, (..., 4): [cos(yaw/2), 0, 0, sin(yaw/2)]."""
    return from_axis_angle(Z_AXIS, yaw)


def normalize(q: np.ndarray) -> np.ndarray:
    """Scale to unit norm, shape (..., 4)."""
    q = np.asarray(q, float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion, (..., 4) -> (..., 3, 3)."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def angle_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation angle (radians, in [0, pi]) taking p to q; q and -q count as the same rotation."""
    dot = np.abs(np.sum(normalize(p) * normalize(q), axis=-1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


# --- closed-form derivatives (the kinematic generative model's Jacobians) ---------------------------
# For the Hamilton product p * q = L(p) q = R(q) p, with L, R (4, 4). For rotate(q, v) =
# v + 2 w (u x v) + 2 u x (u x v) (q = [w, u]), the exact derivatives of that polynomial (valid off the
# unit sphere too, so finite differences agree).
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
