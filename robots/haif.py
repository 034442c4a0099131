"""The HAIF whole-body controller for a simulated Fetch: its base geometry read off the robot, and
one control tick from the robot's observation to its 10-D action.

`models.haif` knows nothing of MuJoCo; this is where the robot's numbers (wheel radius and
separation, where the arm's root sits on the base) are handed to it.
"""
from __future__ import annotations

import numpy as np

from models import quaternion as quat
from models.haif.arm import ArmParams
from models.haif.controller import FlowParams
from models.haif.whole_body import BaseParams, WholeBodyController
from models.obstacles import ObstacleQuery
from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
from robots.robot import FetchRobot


def base_params(robot: FetchRobot, **overrides) -> BaseParams:
    """The Fetch's wheels and the arm root's pose in the base frame, from the robot's current state.

    overrides: any other `BaseParams` field (precisions, kappa_base, kappa_arm, ...).
    """
    chain = robot.arm_chain()
    x, y, yaw = robot.observe()["base_pose"]
    to_base = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), -yaw)
    offset_pos = quat.rotate(to_base, chain.root_pos - np.array([x, y, 0.0]))
    offset_quat = quat.multiply(to_base, chain.root_quat)
    return BaseParams(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(offset_pos), tuple(offset_quat), **overrides)


def whole_body_controller(robot: FetchRobot, arm: ArmParams = ArmParams(ee_max_speed=0.3),
                          flow: FlowParams = FlowParams(), obstacles: ObstacleQuery | None = None,
                          **base_overrides) -> WholeBodyController:
    """A whole-body controller for `robot`, its beliefs reset to the robot's present state.

    base_overrides: `BaseParams` fields other than the robot's geometry (see `base_params`)."""
    controller = WholeBodyController(robot.arm_chain(), base_params(robot, **base_overrides), arm, flow,
                                     obstacles=obstacles)
    obs = robot.observe()
    controller.reset(obs["joint"], obs["wheel_pos"], obs["base_pose"])
    return controller


def control_tick(robot: FetchRobot, controller: WholeBodyController, gripper: float = 0.0) -> np.ndarray:
    """Observe, run one controller tick, apply [V, omega, 7 arm velocities, gripper]; returns the action (10,)."""
    obs = robot.observe()
    forward, turn, arm = controller.step(obs["joint"], obs["joint_vel"], obs["wheel_pos"], obs["base_pose"])
    action = np.concatenate([[forward, turn], arm, [gripper]])
    robot.step(action)
    return action
