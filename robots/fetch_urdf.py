"""The Fetch numbers the MuJoCo model is built from (Fetch URDF, habitat's rest pose).

Plain data only (no mujoco), so tests can build an independent forward kinematics from the same
table the model uses. Lengths in metres, angles in radians, quaternions w-x-y-z.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmJoint:
    """One revolute arm joint of the URDF: its origin in the parent link, axis, limits and speed.

    `lower`/`upper` are +-inf for continuous joints; `effort` is the URDF torque limit (N m).
    """

    joint: str
    link: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float
    upper: float
    max_velocity: float
    effort: float
    mass: float
    radius: float        # capsule radius of the link's collision geometry

    @property
    def continuous(self) -> bool:
        return not np.isfinite(self.lower)


_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
_INF = float("inf")

# The arm from torso_lift_link down (URDF joint table; every rpy is zero).
ARM_TABLE: tuple[ArmJoint, ...] = (
    ArmJoint("shoulder_pan_joint", "shoulder_pan_link", (0.119525, 0.0, 0.34858), _Z, -1.6056, 1.6056, 1.256, 33.82, 2.5587, 0.060),
    ArmJoint("shoulder_lift_joint", "shoulder_lift_link", (0.117, 0.0, 0.06), _Y, -1.221, 1.518, 1.454, 131.76, 2.6615, 0.060),
    ArmJoint("upperarm_roll_joint", "upperarm_roll_link", (0.219, 0.0, 0.0), _X, -_INF, _INF, 1.571, 76.94, 2.3311, 0.055),
    ArmJoint("elbow_flex_joint", "elbow_flex_link", (0.133, 0.0, 0.0), _Y, -2.251, 2.251, 1.521, 66.18, 2.1299, 0.055),
    ArmJoint("forearm_roll_joint", "forearm_roll_link", (0.197, 0.0, 0.0), _X, -_INF, _INF, 1.571, 29.35, 1.6563, 0.050),
    ArmJoint("wrist_flex_joint", "wrist_flex_link", (0.1245, 0.0, 0.0), _Y, -2.16, 2.16, 2.268, 25.70, 1.7250, 0.045),
    ArmJoint("wrist_roll_joint", "wrist_roll_link", (0.1385, 0.0, 0.0), _X, -_INF, _INF, 2.268, 7.36, 0.1354, 0.040),
)
GRIPPER_ORIGIN = (0.16645, 0.0, 0.0)          # fixed gripper_axis joint, from wrist_roll_link
GRIPPER_MASS = 1.5175
EE_OFFSET = (0.08, 0.0, 0.0)                  # habitat's end-effector point, in gripper_link

ARM_JOINTS: tuple[str, ...] = tuple(j.joint for j in ARM_TABLE)
ARM_LINKS: tuple[str, ...] = tuple(j.link for j in ARM_TABLE)
ARM_LOWER = np.array([j.lower for j in ARM_TABLE])
ARM_UPPER = np.array([j.upper for j in ARM_TABLE])
ARM_MAX_VELOCITY = np.array([j.max_velocity for j in ARM_TABLE])
ARM_CONTINUOUS = np.array([j.continuous for j in ARM_TABLE])
ARM_REST = np.array([-0.45, -1.08, 0.1, 0.935, -0.001, 1.573, 0.005])

# Base, torso and head.
BASE_MASS = 70.1294
TORSO_ORIGIN = (-0.086875, 0.0, 0.37743)      # torso_lift_joint origin in base_link (prismatic z)
TORSO_HEIGHT = 0.15                           # the torso is fixed at this lift (habitat)
TORSO_MASS = 10.7796
HEAD_PAN_ORIGIN = (0.053125, 0.0, 0.603001)   # in torso_lift_link
HEAD_TILT_ORIGIN = (0.14253, 0.0, 0.057999)   # in head_pan_link
HEAD_CAMERA_OFFSET = (0.0552, 0.0, 0.0227)    # from head_tilt_link, untilted axes: puts the camera at (0.164, 0, 1.211) from base_link
HEAD_TILT = 0.5                               # fixed downward pitch of the head (rad): sees the floor ahead and table tops
WHEEL_RADIUS = 0.0605
WHEEL_SEPARATION = 0.37476
WHEEL_ORIGIN_X, WHEEL_ORIGIN_Z = 0.0013, 0.0553
WHEEL_MASS = 4.3778
FOOTPRINT_RADIUS = 0.30
CAMERA_FOVY_DEG = 90.0                        # square images: vertical FOV = horizontal FOV
