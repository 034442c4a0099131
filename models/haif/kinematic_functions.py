"""The kinematic generative functions g_e of the arm, with closed-form Jacobians.

Link pose = [t (3), q (4)] (position and w-x-y-z quaternion in the world). For joint j with the
previous link's pose (t', q') (DESIGN.md section 4, the paper's g_e):

    g_e(theta, [t'; q']) = [t' + Im(q' * [0, t_j] * conj(q')) ; q' * q_j(theta)]

- `OffsetJoint` (any MuJoCo hinge): t_j = offset_pos, q_j = offset_quat * q_axis(theta).
- `DHJoint`: t_j = [l cos(theta), l sin(theta), d], q_j = q_z(theta) * q_x(alpha)
  = [c_t c_a, c_t s_a, s_t s_a, s_t c_a] (c_t = cos(theta/2), s_a = sin(alpha/2), ...).
- `FixedOffset`: a rigid offset with no joint (the end-effector point).
"""
from __future__ import annotations

import numpy as np

from fg_engine.continuous import GenerativeFunction
from models.kinematics import compose, joint_rotation
from models.quaternion import axis_angle_derivative, left_matrix, right_matrix, rotate_jacobians


def _compose(prev: np.ndarray, t_local: np.ndarray, q_local: np.ndarray):
    """Pose (7,) of a frame at (t_local, q_local) in the frame `prev`, and the pieces for Jacobians."""
    return np.concatenate(compose(prev[:3], prev[3:], t_local, q_local))


def _prev_jacobian(prev: np.ndarray, t_local: np.ndarray, q_local: np.ndarray) -> np.ndarray:
    """d pose / d prev (7, 7)."""
    jac = np.zeros((7, 7))
    jac[:3, :3] = np.eye(3)
    jac[:3, 3:], _ = rotate_jacobians(prev[3:], t_local)
    jac[3:, 3:] = right_matrix(q_local)
    return jac


class FixedOffset(GenerativeFunction):
    """pose = prev composed with a fixed (offset_pos (3,), offset_quat (4,)); input: prev (7,)."""

    input_dims, output_dim = (7,), 7
    parameters = frozenset({"offset_pos", "offset_quat"})

    def __init__(self, offset_pos: np.ndarray, offset_quat: np.ndarray) -> None:
        self.offset_pos, self.offset_quat = np.asarray(offset_pos, float), np.asarray(offset_quat, float)

    def __call__(self, prev: np.ndarray) -> np.ndarray:
        return _compose(prev, self.offset_pos, self.offset_quat)

    def jacobians(self, prev: np.ndarray) -> list[np.ndarray]:
        return [_prev_jacobian(prev, self.offset_pos, self.offset_quat)]


class OffsetJoint(GenerativeFunction):
    """A hinge at (offset_pos, offset_quat) in the previous link, turning about `axis` (unit, (3,)).
    Inputs: theta (1,), prev (7,)."""

    input_dims, output_dim = (1, 7), 7
    parameters = frozenset({"offset_pos", "offset_quat", "axis"})

    def __init__(self, offset_pos: np.ndarray, offset_quat: np.ndarray, axis: np.ndarray) -> None:
        self.offset_pos = np.asarray(offset_pos, float)
        self.offset_quat = np.asarray(offset_quat, float)
        self.axis = np.asarray(axis, float)

    def local(self, theta: float) -> np.ndarray:
        return joint_rotation(self.offset_quat, self.axis, theta)

    def __call__(self, theta: np.ndarray, prev: np.ndarray) -> np.ndarray:
        return _compose(prev, self.offset_pos, self.local(theta[0]))

    def jacobians(self, theta: np.ndarray, prev: np.ndarray) -> list[np.ndarray]:
        return self.evaluate(theta, prev)[1]

    def evaluate(self, theta: np.ndarray, prev: np.ndarray):
        q_local = self.local(theta[0])
        d_theta = np.zeros((7, 1))
        dq_local = left_matrix(self.offset_quat) @ axis_angle_derivative(self.axis, theta[0])
        d_theta[3:, 0] = left_matrix(prev[3:]) @ dq_local
        return _compose(prev, self.offset_pos, q_local), [d_theta, _prev_jacobian(prev, self.offset_pos, q_local)]


class DHJoint(GenerativeFunction):
    """A Denavit-Hartenberg joint with link length l, offset d, twist alpha. Inputs: theta (1,), prev (7,)."""

    input_dims, output_dim = (1, 7), 7

    def __init__(self, length: float, offset: float, twist: float) -> None:
        self.length, self.offset, self.twist = float(length), float(offset), float(twist)

    def local(self, theta: float) -> tuple[np.ndarray, np.ndarray]:
        ct, st = np.cos(theta / 2), np.sin(theta / 2)
        ca, sa = np.cos(self.twist / 2), np.sin(self.twist / 2)
        t_local = np.array([self.length * np.cos(theta), self.length * np.sin(theta), self.offset])
        return t_local, np.array([ct * ca, ct * sa, st * sa, st * ca])

    def __call__(self, theta: np.ndarray, prev: np.ndarray) -> np.ndarray:
        return _compose(prev, *self.local(theta[0]))

    def jacobians(self, theta: np.ndarray, prev: np.ndarray) -> list[np.ndarray]:
        return self.evaluate(theta, prev)[1]

    def evaluate(self, theta: np.ndarray, prev: np.ndarray):
        th = theta[0]
        t_local, q_local = self.local(th)
        ct, st = np.cos(th / 2), np.sin(th / 2)
        ca, sa = np.cos(self.twist / 2), np.sin(self.twist / 2)
        dt_local = np.array([-self.length * np.sin(th), self.length * np.cos(th), 0.0])
        dq_local = 0.5 * np.array([-st * ca, -st * sa, ct * sa, ct * ca])
        d_rot_dq, d_rot_dv = rotate_jacobians(prev[3:], t_local)
        d_theta = np.concatenate([d_rot_dv @ dt_local, left_matrix(prev[3:]) @ dq_local])[:, None]
        return _compose(prev, t_local, q_local), [d_theta, _prev_jacobian(prev, t_local, q_local)]
