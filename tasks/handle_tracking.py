"""Pulling a drawer or a door by its handle: a whole-body end-effector pose tracker and the path a
grasped handle's hand must follow.

`PoseTracker` turns a desired end-effector pose into the benchmark's 10-D action by damped least
squares on MuJoCo's site Jacobian of `ee`, with the base's two inputs as columns: the forward
speed V moves the base along its heading, (cos yaw, sin yaw), omega turns it. With
e = [k_p (p* - p), k_r log(R* R^T)] (6,) and J (6, 9) over [V, omega, 7 arm velocities],
u = W J^T (J W J^T + lambda^2 I)^-1 e, scaled down uniformly to stay inside the action bounds.

`HandlePath` gives the hand pose that keeps a grasp (a weld) on articulated `body` while its joint
moves to q: the hand's pose relative to the link, captured at the grasp, carried by the joint's
motion (a translation along a slide axis, a rotation about a hinge axis through its anchor).
"""
from __future__ import annotations

import mujoco
import numpy as np

from robots.action import ACTION_HIGH, ARM_SLICE, GRIPPER_INDEX
from robots.fetch import ARM_JOINTS, BASE_JOINTS


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) of `angle` about unit `axis` (3,) (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """World-frame rotation vector (3,) taking rotation matrix `current` (3, 3) to `target`."""
    quat, vel = np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(quat, (target @ current.T).ravel())
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


class PoseTracker:
    """Actions that drive the `ee` site of the Fetch in model/data to a pose (see module docstring)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, gain_pos: float = 4.0, gain_rot: float = 3.0,
                 damping: float = 0.05, base_weight: float = 0.5) -> None:
        self.model, self.data = model, data
        self.site = model.site("ee").id
        self.base_dofs = [int(model.joint(name).dofadr[0]) for name in BASE_JOINTS]
        self.arm_dofs = [int(model.joint(name).dofadr[0]) for name in ARM_JOINTS]
        self.yaw_qpos = int(model.joint(BASE_JOINTS[2]).qposadr[0])
        self.gains = np.array([gain_pos] * 3 + [gain_rot] * 3)
        self.damping = damping
        self.weights = np.array([base_weight, base_weight] + [1.0] * 7)

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The ee site's (position (3,), rotation (3, 3)) now."""
        return self.data.site_xpos[self.site].copy(), self.data.site_xmat[self.site].reshape(3, 3).copy()

    def jacobian(self) -> np.ndarray:
        """(6, 9): ee linear and angular velocity per unit [V, omega, 7 arm joint velocities]."""
        jacp, jacr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jacp, jacr, self.site)
        full = np.vstack([jacp, jacr])
        yaw = self.data.qpos[self.yaw_qpos]
        x, y, turn = self.base_dofs
        forward = np.cos(yaw) * full[:, x] + np.sin(yaw) * full[:, y]
        return np.column_stack([forward, full[:, turn], full[:, self.arm_dofs]])

    def action(self, target_pos, target_rot, gripper: float = 0.0, feedforward=None) -> np.ndarray:
        """The (10,) action towards the pose (target_pos (3,), target_rot (3, 3)); feedforward: an
        optional ee twist (6,) [linear, angular] the target itself moves with."""
        pos, rot = self.pose()
        error = self.gains * np.concatenate([np.asarray(target_pos) - pos, rotation_error(np.asarray(target_rot), rot)])
        if feedforward is not None:
            error = error + np.asarray(feedforward)
        jac = self.jacobian()
        weighted = jac * self.weights
        u = self.weights * (weighted.T @ np.linalg.solve(weighted @ jac.T + self.damping ** 2 * np.eye(6), error))
        over = np.max(np.abs(u) / ACTION_HIGH[:GRIPPER_INDEX])
        if over > 1.0:
            u = u / over
        action = np.zeros(10)
        action[:2], action[ARM_SLICE], action[GRIPPER_INDEX] = u[:2], u[2:], gripper
        return action


class HandlePath:
    """Hand poses that keep the current grasp on articulated `body` as its joint moves."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, body: str) -> None:
        body_id = model.body(body).id
        self.joint = int(model.body_jntadr[body_id])
        self.slide = model.jnt_type[self.joint] == mujoco.mjtJoint.mjJNT_SLIDE
        self.qpos = int(model.jnt_qposadr[self.joint])
        site = model.site("ee").id
        self.q0 = float(data.qpos[self.qpos])
        self.axis, self.anchor = data.xaxis[self.joint].copy(), data.xanchor[self.joint].copy()
        self.pos0, self.rot0 = data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()

    def pose(self, q: float) -> tuple[np.ndarray, np.ndarray]:
        """(position (3,), rotation (3, 3)) of the hand when the joint is at q."""
        delta = q - self.q0
        if self.slide:
            return self.pos0 + delta * self.axis, self.rot0
        turn = axis_angle_matrix(self.axis, delta)
        return self.anchor + turn @ (self.pos0 - self.anchor), turn @ self.rot0

    def twist(self, q: float, q_rate: float) -> np.ndarray:
        """The hand's twist (6,) [linear, angular] when the joint moves at q_rate through q."""
        if self.slide:
            return np.concatenate([q_rate * self.axis, np.zeros(3)])
        pos, _ = self.pose(q)
        omega = q_rate * self.axis
        return np.concatenate([np.cross(omega, pos - self.anchor), omega])
