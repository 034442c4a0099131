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
from models.binding import ActionReader, ActionVariables, ObservationBinding, ObstacleFeed
from models.goals import GoalSet
from models.haif.fixed_arm import ArmHandles, declare_arm
from models.haif.whole_body import BaseGeometry, WholeBodyHandles, declare_whole_body
from models.kinematics import KinematicChain
from models.obstacles import ObstacleSource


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
        if self.scheduler.step_count == 0:
            self.scheduler.plan()                   # before the feed: what it calls compiles in the plan's batch
        self.binding.feed(observation)
        self.events = self.scheduler.step()
        return self.reader.read()

    def arm_command(self) -> np.ndarray:
        """The arm's joint velocity commands (n,) of the last tick, for arms of any joint count."""
        return self.handles.arm.action.value.copy()


def standalone_whole_body(chain: KinematicChain, geometry: BaseGeometry, *, obstacles: ObstacleSource | None = None,
                          level: str = "whole_body", prefix: str = "wb", **params) -> Standalone:
    """A whole-body controller alone; params: declare_whole_body's (arm, base, flow, events, dt)."""
    graph = Graph(f"{prefix}_whole_body")
    handles = declare_whole_body(graph, level, prefix, chain, geometry, **params)
    readings: Sequence = handles.sensors()
    if obstacles is not None:
        readings = list(readings) + [ObstacleFeed(obstacles, handles.ports.obstacles)]
    reader = ActionReader(graph, handles.actions, geometry.wheel_radius, geometry.wheel_separation)
    return Standalone(graph, handles, ObservationBinding(graph, readings), reader)


def standalone_arm(chain: KinematicChain, *, obstacles: ObstacleSource | None = None, level: str = "arm",
                   prefix: str = "arm", root_pose: bool = False, **params) -> Standalone:
    """A fixed-base arm controller alone; params: declare_arm's (arm, flow, events, dt)."""
    graph = Graph(f"{prefix}_arm")
    handles = declare_arm(graph, level, prefix, chain, **params)
    readings: list = handles.sensors(root_pose)
    if obstacles is not None:
        readings.append(ObstacleFeed(obstacles, handles.ports.obstacles))
    # the 10-D action has 7 arm entries; other arms read `arm_command()` instead
    actions = handles.actions if chain.n_joints == 7 else ActionVariables(gripper=handles.actions.gripper)
    return Standalone(graph, handles, ObservationBinding(graph, readings), ActionReader(graph, actions))
