"""Arm postures and hand orientations the skills use (Fetch, DESIGN.md / HAB_REFERENCE.md).

The end-effector point is 0.08 m past gripper_link along its x axis (the approach axis); every
ee goal refers to that point, and the magic grasp snaps an object whose centre lies within 0.15 m
of it. Orientations are w-x-y-z quaternions of the gripper frame in the world.
"""
from __future__ import annotations

import numpy as np

from models import quaternion as quat

#: habitat's Fetch rest configuration (rad): the folded arm while driving and after a skill
ARM_REST = np.array([-0.45, -1.08, 0.1, 0.935, -0.001, 1.573, 0.005])
#: carrying an object: the rest pose with the shoulder raised, the elbow opened and the wrist bent
#: down, so the hand is at 1.09 m (0.18 m higher than at rest, 0.11 m nearer the base) and the
#: object hanging from it clears counter tops (0.9 m) and chair backs; every link within 0.62 m of
#: the base centre, each joint at least 0.07 rad inside its limits
ARM_CARRY = np.array([-0.45, -1.15, 0.1, 0.45, -0.001, 2.05, 0.005])
#: the unfolded arm: the three roll joints level, the rest free for the end-effector goal
ARM_READY = np.array([np.nan, np.nan, 0.0, np.nan, 0.0, np.nan, 0.0])
#: metres past gripper_link of the end-effector point; the magic grasp's reach
EE_OFFSET = 0.08
GRASP_REACH = 0.15


def hand_pointing(direction: np.ndarray) -> np.ndarray:
    """Quaternion (4,) turning the gripper's x axis onto `direction` (3,) with its y axis kept
    horizontal (yaw first, then pitch)."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    yaw = np.arctan2(d[1], d[0]) if np.hypot(d[0], d[1]) > 1e-9 else 0.0
    pitch = -np.arcsin(np.clip(d[2], -1.0, 1.0))
    return quat.multiply(quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw),
                         quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), pitch))


def hand_down(yaw: float = 0.0) -> np.ndarray:
    """Top-grasp orientation: the approach axis pointing down, the fingers' closing line at `yaw`."""
    return quat.multiply(quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw),
                         quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.pi / 2))
