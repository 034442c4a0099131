"""The Fetch's numbers for the HAIF controller: its base geometry read off the simulated robot.

`models.haif` knows nothing of MuJoCo; this is where the robot's wheel radius and separation and
the pose of the arm's root on the base are handed to it (`base_geometry`), with the arm chain
from `FetchRobot.arm_chain()`. The controller itself is a declaration into the agent's graph
(`models.haif.whole_body.declare_whole_body`); `fetch_whole_body` is the stand-alone form for
scripts and tests that run the controller alone.
"""
from __future__ import annotations

import numpy as np

from models import quaternion as quat
from models.haif.standalone import Standalone, standalone_whole_body
from models.haif.whole_body import BaseGeometry
from models.obstacles import ObstacleSource
from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
from robots.robot import FetchRobot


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
