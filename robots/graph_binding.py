"""The robot in the graph: a FetchRobot's readings to observation ports, action variables to its action.

One control tick (DESIGN.md section 2): read the sensors -> `graph.observe(port, value)` for every
bound reading -> the scheduler runs every level that is due -> read the action variables ->
apply the 10-D action. The binding itself (`SensorPort`, `ObservationBinding`, `ActionVariables`,
`ActionReader`) is plain data in models.binding, so an agent fed Gymnasium observation dicts uses
it without a simulator; `RobotInGraph` closes the loop on a FetchRobot with the Fetch's wheel
geometry and adds camera ports, which render only when bound.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from fg_engine import Event, Scheduler
from models.binding import (ActionReader, ActionVariables, BindingError, ObservationBinding, ObstacleFeed,  # noqa: F401
                            SensorPort, check_port, holding_index)
from robots.action import clip_action
from robots.fetch_urdf import WHEEL_RADIUS, WHEEL_SEPARATION

CAMERA_KINDS = ("point_cloud", "rgbd")


@dataclass(frozen=True)
class CameraPort:
    """Camera `camera` rendered each tick and fed to `port`: kind "point_cloud" gives (n, 6) world
    xyz + rgb in [0, 1]; kind "rgbd" gives the pair (rgb uint8 (s, s, 3), depth float32 (s, s) m)."""

    camera: str
    port: str
    kind: str = "point_cloud"

    def __post_init__(self) -> None:
        if self.kind not in CAMERA_KINDS:
            raise BindingError(f"camera port {self.port!r}: kind must be one of {CAMERA_KINDS}, got {self.kind!r}")


@dataclass(frozen=True)
class Tick:
    """What one control tick saw and did: the observation fed, the (clipped) action applied, the events."""

    observation: dict
    action: np.ndarray
    events: list[Event]


class RobotInGraph:
    """Closes the loop between a FetchRobot and a graph run by `scheduler`.

    sensors: as ObservationBinding (keys of FetchRobot.observe()); cameras: CameraPorts, rendered
    every tick (and only these); actions: ActionVariables.
    """

    def __init__(self, robot, scheduler: Scheduler, sensors: Sequence[SensorPort | ObstacleFeed] | Mapping[str, str],
                 actions: ActionVariables, cameras: Sequence[CameraPort] = ()):
        self.robot, self.scheduler = robot, scheduler
        graph = scheduler.graph
        self.observations = ObservationBinding(graph, sensors)
        self.actions = ActionReader(graph, actions, WHEEL_RADIUS, WHEEL_SEPARATION)
        self.cameras = tuple(cameras)
        for camera in self.cameras:
            check_port(graph, camera.port, f"camera {camera.camera!r}")

    def tick(self) -> Tick:
        """Sensors -> ports -> scheduler.step() -> action variables -> robot.step(action)."""
        observation = self.robot.observe()
        self.observations.feed(observation)
        graph = self.scheduler.graph
        for camera in self.cameras:
            frame = (self.robot.point_cloud(camera.camera) if camera.kind == "point_cloud"
                     else self.robot.rgbd(camera.camera))
            graph.observe(camera.port, frame)
        events = self.scheduler.step()
        action = clip_action(self.actions.read())
        self.robot.step(action)
        return Tick(observation, action, events)
