"""The Fetch's numbers for the HAIF controller: its base geometry read off the simulated robot.

`models.haif` knows nothing of MuJoCo; this is where the robot's wheel radius and separation and
the pose of the arm's root on the base are handed to it (`base_geometry`), with the arm chain
from `FetchRobot.arm_chain()`; `fetch_chain()` and `fetch_geometry()` give the same numbers from
the URDF table alone (no scene compiled: an agent's graph can be drawn before the robot exists). The controller itself is a declaration into the agent's graph
(`models.haif.whole_body.declare_whole_body`); `fetch_whole_body` is the stand-alone form for
scripts and tests that run the controller alone.
"""
from __future__ import annotations

import numpy as np

from models import quaternion as quat
from models.haif.standalone import Standalone, standalone_whole_body
from models.haif.whole_body import BaseGeometry
from models.obstacles import ObstacleSource
from models.kinematics import KinematicChain
from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
from robots.fetch_urdf import ARM_TABLE, EE_OFFSET, GRIPPER_ORIGIN, TORSO_HEIGHT, TORSO_ORIGIN
from robots.robot import FetchRobot

_IDENTITY = (1.0, 0.0, 0.0, 0.0)
TORSO_IN_BASE = np.array(TORSO_ORIGIN) + np.array([0.0, 0.0, TORSO_HEIGHT])     # torso_lift_link in base_link


def fetch_chain(base_pose=(0.0, 0.0, 0.0)) -> KinematicChain:
    """The Fetch arm's chain (torso_lift_link to the ee site) from the URDF table, the base at
    `base_pose` (x, y, yaw): what FetchRobot.arm_chain() extracts from MuJoCo (every rpy is zero)."""
    x, y, yaw = base_pose
    yaw_quat = quat.from_yaw(yaw)
    return KinematicChain(
        names=tuple(j.joint for j in ARM_TABLE), offset_pos=np.array([j.origin for j in ARM_TABLE]),
        offset_quat=np.tile(_IDENTITY, (len(ARM_TABLE), 1)), axis=np.array([j.axis for j in ARM_TABLE]),
        lower=np.array([j.lower for j in ARM_TABLE]), upper=np.array([j.upper for j in ARM_TABLE]),
        max_velocity=np.array([j.max_velocity for j in ARM_TABLE]),
        ee_pos=np.array(GRIPPER_ORIGIN) + np.array(EE_OFFSET), ee_quat=np.array(_IDENTITY),
        root_pos=np.array([x, y, 0.0]) + quat.rotate(yaw_quat, TORSO_IN_BASE), root_quat=yaw_quat)


def fetch_geometry() -> BaseGeometry:
    """The Fetch's base geometry from the URDF table (what base_geometry(robot) reads off MuJoCo)."""
    return BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(TORSO_IN_BASE), _IDENTITY)


def base_geometry(robot: FetchRobot) -> BaseGeometry:
    """The Fetch's wheels and the arm root's pose in the base frame, from the robot's current state."""
    chain = robot.arm_chain()
    x, y, yaw = robot.observe()["base_pose"]
    to_base = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), -yaw)
    offset_pos = quat.rotate(to_base, chain.root_pos - np.array([x, y, 0.0]))
    offset_quat = quat.normalize(quat.multiply(to_base, chain.root_quat))
    return BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(offset_pos), tuple(offset_quat))


def fetch_whole_body(robot: FetchRobot, obstacles: ObstacleSource | None = None, **params) -> Standalone:
    """A stand-alone whole-body controller for `robot`, its beliefs reset to the robot's present
    state. params: declare_whole_body's (arm, base, flow, events, dt). Each tick:
    `robot.step(controller.step(robot.observe()))`."""
    controller = standalone_whole_body(robot.arm_chain(), base_geometry(robot), obstacles=obstacles, **params)
    controller.reset(robot.observe())
    return controller
