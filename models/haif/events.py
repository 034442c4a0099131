"""The controller's upward events, declared on its level (fg_engine's event mechanism).

- goal reached: the sensed end-effector stays within `threshold` of the active ee goal for
  `ticks` ticks (fg_engine.continuous.GoalReached);
- grasp failed: a grasp was commanded and, `ticks` ticks later, the holding flag still reads
  false (fg_engine.continuous.GraspFailed).
Both controllers (ArmController, WholeBodyController) expose `graph`, `LEVEL`, `arm`,
`sensed_ee` (the ee point at the sensed state) and a `gripper` (GripperState).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.continuous import GoalReached, GraspFailed


@dataclass
class GripperState:
    """What the level knows about the gripper this tick (set by the robot adapter)."""

    commanded: bool = False
    holding: bool = False


def ee_goal_error(controller) -> float:
    goal = controller.arm.ee_goal
    if goal.gain == 0.0 or controller.sensed_ee is None:
        return np.inf
    return float(np.linalg.norm(controller.sensed_ee - goal.setpoint[:3]))


def add_goal_reached(controller, modality: str = "goal_reached", threshold: float = 0.02, ticks: int = 5,
                     observation: int = 0) -> GoalReached:
    source = GoalReached(modality, lambda graph: ee_goal_error(controller), threshold, ticks, observation,
                         source=controller.LEVEL)
    controller.graph.level(controller.LEVEL).event_sources.append(source)
    return source


def add_grasp_failed(controller, modality: str = "grasp_failed", ticks: int = 10, observation: int = 1) -> GraspFailed:
    gripper = controller.gripper
    source = GraspFailed(modality, lambda graph: gripper.commanded, lambda graph: gripper.holding, ticks,
                         observation, source=controller.LEVEL)
    controller.graph.level(controller.LEVEL).event_sources.append(source)
    return source
