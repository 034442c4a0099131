"""The benchmark's 10-D action in physical units and its bounds (DESIGN.md section 9).

Layout: [V (m/s), omega (rad/s), 7 arm joint velocities (rad/s), gripper (> 0 grasp, < 0 release,
0 keep)]. Arm bounds are the URDF velocity limits.
"""
from __future__ import annotations

import numpy as np

from robots.fetch_urdf import ARM_MAX_VELOCITY

ACTION_DIM = 10
MAX_FORWARD_SPEED = 1.0      # m/s
MAX_TURN_RATE = 1.5          # rad/s
BASE_SLICE = slice(0, 2)
ARM_SLICE = slice(2, 9)
GRIPPER_INDEX = 9

ACTION_LOW = np.concatenate([[-MAX_FORWARD_SPEED, -MAX_TURN_RATE], -ARM_MAX_VELOCITY, [-1.0]])
ACTION_HIGH = np.concatenate([[MAX_FORWARD_SPEED, MAX_TURN_RATE], ARM_MAX_VELOCITY, [1.0]])
ACTION_LOW.setflags(write=False)
ACTION_HIGH.setflags(write=False)


class ActionError(ValueError):
    """An action of the wrong shape or with non-finite entries."""


def clip_action(action) -> np.ndarray:
    """Validate a (10,) action and clip it to [ACTION_LOW, ACTION_HIGH]; returns a new float array."""
    array = np.asarray(action, dtype=float)
    if array.shape != (ACTION_DIM,):
        raise ActionError(f"action must have shape ({ACTION_DIM},), got {array.shape}")
    if not np.isfinite(array).all():
        raise ActionError(f"action has non-finite entries at indices {np.flatnonzero(~np.isfinite(array)).tolist()}")
    return np.minimum(np.maximum(array, ACTION_LOW), ACTION_HIGH)


def make_action(forward: float = 0.0, turn: float = 0.0, arm=None, gripper: float = 0.0) -> np.ndarray:
    """Assemble a (10,) action from its parts (arm: (7,) joint velocities, default zeros)."""
    action = np.zeros(ACTION_DIM)
    action[0], action[1], action[GRIPPER_INDEX] = forward, turn, gripper
    if arm is not None:
        arm = np.asarray(arm, dtype=float)
        if arm.shape != (7,):
            raise ActionError(f"arm velocities must have shape (7,), got {arm.shape}")
        action[ARM_SLICE] = arm
    return action
