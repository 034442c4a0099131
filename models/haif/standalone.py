"""A controller on its own: the same declarations in a graph of their own, with their own scheduler.

For scripts that run one controller and nothing above it (examples/reach.py, the haif_step
benchmark, tests); an agent declares the controller into its own graph instead and owns the tick.
One `step(observation)`: the binding feeds the ports, the scheduler runs the level, the reader
returns the (10,) action (V, omega from the wheel velocity actions; the goal set's gripper).
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from fg_engine import Graph, Scheduler
from models.binding import ActionReader, ObservationBinding, ObstacleFeed, SensorPort
from models.goals import GoalSet
from models.haif.fixed_arm import ArmHandles, declare_arm
from models.haif.whole_body import BaseGeometry, WholeBodyHandles, declare_whole_body
from models.kinematics import KinematicChain
from models.obstacles import ObstacleSource


def whole_body_sensors(handles: WholeBodyHandles) -> list[SensorPort]:
    """The observation dict's keys (DESIGN.md section 9) bound to a whole-body controller's ports."""
    ports = handles.ports
    return [SensorPort(("joint", "joint_vel"), ports.joints), SensorPort("wheel_pos", ports.wheels),
            SensorPort("base_pose", ports.base_pose), SensorPort("is_holding", ports.is_holding)]


def arm_sensors(handles: ArmHandles, root_pose: bool = False) -> list[SensorPort]:
    """The keys bound to a fixed-base arm's ports (`root_pose` (7,) only when the root moves)."""
    ports = handles.ports
    sensors = [SensorPort(("joint", "joint_vel"), ports.joints)]
    return sensors + ([SensorPort("root_pose", ports.root_pose)] if root_pose else [])


class Standalone:
    """graph, handles (a declaration in it), the binding and the action reader; its own scheduler."""

    def __init__(self, graph: Graph, handles: WholeBodyHandles | ArmHandles, binding: ObservationBinding,
                 reader: ActionReader) -> None:
        self.graph, self.handles, self.binding, self.reader = graph, handles, binding, reader
        self.scheduler = Scheduler(graph, record_free_energy=False)
        self.events: list = []                      # the events of the last tick

    def reset(self, observation: Mapping[str, np.ndarray]) -> None:
        self.handles.reset(observation)

    def write_goal(self, goal: GoalSet) -> bool:
        return self.handles.goal.write(goal)

    def step(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """One tick: ports <- observation, scheduler.step(), the (10,) action (unclipped)."""
        self.binding.feed(observation)
        self.events = self.scheduler.step()
        return self.reader.read()


def standalone_whole_body(chain: KinematicChain, geometry: BaseGeometry, *, obstacles: ObstacleSource | None = None,
                          level: str = "whole_body", prefix: str = "wb", **params) -> Standalone:
    """A whole-body controller alone; params: declare_whole_body's (arm, base, flow, events, dt)."""
    graph = Graph(f"{prefix}_whole_body")
    handles = declare_whole_body(graph, level, prefix, chain, geometry, **params)
    readings: Sequence = whole_body_sensors(handles)
    if obstacles is not None:
        readings = list(readings) + [ObstacleFeed(obstacles, handles.ports.obstacles)]
    reader = ActionReader(graph, handles.actions, geometry.wheel_radius, geometry.wheel_separation)
    return Standalone(graph, handles, ObservationBinding(graph, readings), reader)


def standalone_arm(chain: KinematicChain, *, obstacles: ObstacleSource | None = None, level: str = "arm",
                   prefix: str = "arm", root_pose: bool = False, **params) -> Standalone:
    """A fixed-base arm controller alone; params: declare_arm's (arm, flow, events, dt)."""
    graph = Graph(f"{prefix}_arm")
    handles = declare_arm(graph, level, prefix, chain, **params)
    readings: list = arm_sensors(handles, root_pose)
    if obstacles is not None:
        readings.append(ObstacleFeed(obstacles, handles.ports.obstacles))
    return Standalone(graph, handles, ObservationBinding(graph, readings), ActionReader(graph, handles.actions))
