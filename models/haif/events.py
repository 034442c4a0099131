"""The controller's upward events, declared on its level (fg_engine's event mechanism).

- goal reached: the sensed end-effector stays within `threshold` of the active ee goal for
  `ticks` ticks (fg_engine.continuous.GoalReached);
- grasp failed: a grasp was commanded and, `ticks` ticks later, the holding flag still reads
  false (fg_engine.continuous.GraspFailed). The holding flag is the robot's `is_holding`
  reading (1,), fed to the observation port `<prefix>.is_holding` (a `Clamp` onto the level's
  `Clamped` variable `<prefix>.holding`), e.g. by robots.graph_binding.ObservationBinding.
Both controllers (ArmController, WholeBodyController) expose `graph`, `LEVEL`, `arm`,
`sensed_ee` (the ee point at the sensed state) and a `gripper` (GripperState).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.continuous import Clamp, Clamped, GoalReached, GraspFailed


@dataclass
class GripperState:
    """The gripper command as the level knows it: `commanded` is True from a grasp command (> 0)
    until a release (< 0); 0 keeps it. Whoever sends the gripper action calls `command`."""

    commanded: bool = False

    def command(self, value: float) -> float:
        """Record the gripper command `value` (> 0 grasp, < 0 release, 0 keep); returns it."""
        if value > 0.0:
            self.commanded = True
        elif value < 0.0:
            self.commanded = False
        return float(value)


def holding_port(controller) -> str:
    return f"{controller.arm.prefix}.is_holding"


def holding_flag(controller) -> Clamped:
    """The level's holding flag (dim 1), declared with its port `<prefix>.is_holding` on first use."""
    name = f"{controller.arm.prefix}.holding"
    graph = controller.graph
    if name in graph.variables:
        return graph.variables[name]
    flag = graph.add_variable(Clamped(name, dim=1, order=1, level=controller.LEVEL))
    graph.add_factor(Clamp(f"{name}_sensor", holding_port(controller), flag, level=controller.LEVEL))
    return flag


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
    """The event fires once per attempt, on the `ticks`-th tick of a commanded grasp (counting the
    tick the command is recorded in) whose holding flag (port `<prefix>.is_holding`) reads < 0.5."""
    gripper, flag = controller.gripper, holding_flag(controller)
    source = GraspFailed(modality, lambda graph: gripper.commanded, lambda graph: flag.mean[0, 0] > 0.5, ticks,
                         observation, source=controller.LEVEL)
    controller.graph.level(controller.LEVEL).event_sources.append(source)
    return source
