"""The controller's upward events, declared on its level (fg_engine's event mechanism).

Modalities, prefixed with the controller's port prefix (`EventModalities`):
- `<prefix>.goal_reached`: every active term of the goal set is within its tolerance (ee
  position, ee orientation, base position, explicit heading, fixed joints) for `reached_ticks`
  consecutive ticks, judged on the sensed state (the readings of this tick through the model's
  own forward kinematics);
- `<prefix>.timeout`: the goal was not reached within `timeout_ticks`, or its error made no
  progress for `stall_ticks`: a goal that cannot be reached ends in an event, never in silence;
- `<prefix>.grasped` / `<prefix>.grasp_failed`: a grasp is commanded (the goal set's gripper
  > 0) and the holding flag turns true / still reads false `grasp_ticks` ticks later. The flag is
  the robot's `is_holding` (1,), fed to port `<prefix>.is_holding`.
Writing a new goal set re-arms all four (models.haif.goal_target.GoalTarget.listeners). A modality
that a level already declared in the graph observes (a likelihood on that port) is delivered to
it and wakes it; the others are declared sinks: `Scheduler.step` returns them to its caller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from fg_engine import Graph
from fg_engine.angles import wrap_float
from fg_engine.continuous import Clamp, Clamped, GoalReached, GoalTimeout, Grasped, GraspFailed
from fg_engine.errors import ModelError
from models import quaternion
from models.goals import GoalSet
from models.haif.goal_target import GRIPPER_DEADBAND, GoalTarget
from models.planar import planar_distance


@dataclass(frozen=True)
class EventParams:
    """Tolerances (m, rad) of goal reached, its tick count, the timeout and the grasp check;
    the observation index each event carries to the level above."""

    ee_tolerance: float = 0.02
    orientation_tolerance: float = 0.1
    base_tolerance: float = 0.1
    heading_tolerance: float = 0.1
    joint_tolerance: float = 0.05
    reached_ticks: int = 5
    timeout_ticks: int = 900            # 30 s at 30 Hz
    stall_ticks: int = 150              # 5 s without the error falling by min_progress
    min_progress: float = 0.02
    grasp_ticks: int = 10
    goal_reached_observation: int = 0
    timeout_observation: int = 0
    grasped_observation: int = 0
    grasp_failed_observation: int = 1

    def __post_init__(self):
        for name in ("ee_tolerance", "orientation_tolerance", "base_tolerance", "heading_tolerance", "joint_tolerance"):
            if not getattr(self, name) > 0:
                raise ModelError(f"EventParams.{name} must be > 0, got {getattr(self, name)}")
        for name in ("reached_ticks", "timeout_ticks", "stall_ticks", "grasp_ticks"):
            if getattr(self, name) < 1:
                raise ModelError(f"EventParams.{name} must be >= 1, got {getattr(self, name)}")


@dataclass(frozen=True)
class EventModalities:
    """The modality (and port) names of a controller's events."""

    goal_reached: str
    timeout: str
    grasped: str
    grasp_failed: str

    @classmethod
    def for_prefix(cls, prefix: str) -> "EventModalities":
        return cls(f"{prefix}.goal_reached", f"{prefix}.timeout", f"{prefix}.grasped", f"{prefix}.grasp_failed")


class SensedState(NamedTuple):
    """The state the readings of a tick imply: ee_position (3,), ee_quaternion (4,) w-x-y-z (None
    when not asked for: a goal without an ee term needs no forward kinematics), joints (n,),
    base_pose (3,) or None (fixed base)."""

    ee_position: np.ndarray
    ee_quaternion: np.ndarray
    joints: np.ndarray
    base_pose: np.ndarray | None


class GoalCheck:
    """`goal_error` of one goal set, its fixed joints found once (the events judge every tick);
    needs_ee: whether the goal has an ee term (else the sensed state need not carry the ee pose)."""

    def __init__(self, goal: GoalSet, params: EventParams) -> None:
        self.goal, self.params = goal, params
        self.needs_ee = goal.ee_position is not None or goal.ee_orientation is not None
        fixed = [] if goal.joints is None else np.flatnonzero(~np.isnan(goal.joints)).tolist()
        # the goal's numbers as Python floats, once (the check runs every tick, on floats)
        self.fixed = list(zip(fixed, goal.joints[fixed].tolist())) if fixed else None    # (joint, goal angle)
        self.base_goal = None if goal.base_position is None else tuple(goal.base_position.tolist())
        self.unit_goal = None if goal.ee_orientation is None else quaternion.normalize(goal.ee_orientation).tolist()
        self.ee_goal = None if goal.ee_position is None else goal.ee_position.tolist()

    def _angle_to_goal(self, q: np.ndarray) -> float:
        """quaternion.angle_between(q, goal orientation) on Python floats, the same operations in
        the same order (the goal normalised once)."""
        w, x, y, z = q.tolist()
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        gw, gx, gy, gz = self.unit_goal
        dot = abs(w / norm * gw + x / norm * gx + y / norm * gy + z / norm * gz)
        return 2.0 * math.acos(min(max(dot, 0.0), 1.0))

    def __call__(self, sensed: SensedState) -> float:
        goal, params = self.goal, self.params
        ratios = []
        if self.ee_goal is not None:
            # np.linalg.norm(p - goal) on Python floats: for 3 entries BLAS's dot sums x*x + y*y + z*z
            # in that order (the test below checks the bits against numpy's)
            (x, y, z), (gx, gy, gz) = sensed.ee_position.tolist(), self.ee_goal
            dx, dy, dz = x - gx, y - gy, z - gz
            ratios.append(math.sqrt(dx * dx + dy * dy + dz * dz) / params.ee_tolerance)
        if goal.ee_orientation is not None:
            ratios.append(self._angle_to_goal(sensed.ee_quaternion) / params.orientation_tolerance)
        if self.fixed is not None:           # on Python floats: the same numbers as numpy's, cheaper for 7
            joints = sensed.joints.tolist()
            worst = max([abs(wrap_float(joints[j] - angle)) for j, angle in self.fixed])
            ratios.append(worst / params.joint_tolerance)
        if sensed.base_pose is not None:
            x, y, yaw = sensed.base_pose.tolist()
            if self.base_goal is not None:
                ratios.append(planar_distance(self.base_goal, x, y) / params.base_tolerance)
            if goal.base_heading is not None:
                ratios.append(abs(wrap_float(yaw - goal.base_heading)) / params.heading_tolerance)
        return float(max(ratios)) / goal.tolerance if ratios else np.inf


def goal_error(goal: GoalSet, sensed: SensedState, params: EventParams) -> float:
    """max over the goal's active terms of error / (tolerance * goal.tolerance) (< 1: reached); inf
    without a goal.

    A face-the-goal heading is a means of driving, not a goal: only an explicit heading counts."""
    return GoalCheck(goal, params)(sensed)


class GoalProgress:
    """The goal error of the current tick, computed once per datum (forward kinematics is the
    dearest part of an event check, and skipped for goals without an ee term). datum: () -> a key
    that changes with every reading; state: (ee: bool) -> SensedState | None."""

    def __init__(self, target: GoalTarget, datum: Callable[[], object],
                 state: Callable[..., SensedState | None], params: EventParams) -> None:
        self.target, self.datum, self.state, self.params = target, datum, state, params
        self._key, self._error = None, np.inf
        self._check = GoalCheck(target.goal, params)

    def __call__(self, graph: Graph) -> float:
        key = (self.datum(), self.target.revision)
        if key != self._key:
            if self._check.goal is not self.target.goal:
                self._check = GoalCheck(self.target.goal, self.params)
            state = self.state(self._check.needs_ee)
            self._key = key
            self._error = np.inf if state is None else self._check(state)
        return self._error


def holding_flag(graph: Graph, level: str, prefix: str) -> tuple[Clamped, str]:
    """The level's holding flag (dim 1) and its port `<prefix>.is_holding`."""
    flag = graph.add_variable(Clamped(f"{prefix}.holding", dim=1, order=1, level=level))
    port = f"{prefix}.is_holding"
    graph.add_factor(Clamp(f"{prefix}.holding_sensor", port, flag, level=level))
    return flag, port


def declare_events(graph: Graph, level: str, prefix: str, target: GoalTarget, progress: GoalProgress,
                   holding: Clamped, params: EventParams) -> EventModalities:
    """Add the four event sources to `level`; goal reached and the timeout re-arm on every new goal."""
    names = EventModalities.for_prefix(prefix)
    attempted = lambda graph: target.grasp_commanded             # noqa: E731
    is_holding = lambda graph: holding.mean[0, 0] > 0.5          # noqa: E731

    def grasp_reached(graph: Graph) -> float:
        """The goal error, infinite while the goal asks to grasp and nothing is held: a grasp is
        reached when it holds. (Reached while closing, the grasp sent goal reached events its step
        ignores; each one made the skill level's belief that the grasp goes on a thousand times
        less likely, and a stray thousandth in the skill's later steps reported it done.)"""
        if target.goal.gripper > GRIPPER_DEADBAND and not is_holding(graph):
            return np.inf
        return progress(graph)

    reached = GoalReached(names.goal_reached, grasp_reached, 1.0, params.reached_ticks,
                          params.goal_reached_observation, source=level)
    timeout = GoalTimeout(names.timeout, progress, 1.0, params.timeout_ticks, params.stall_ticks, params.min_progress,
                          params.timeout_observation, source=level, reached=lambda graph: reached.fired)
    grasped = Grasped(names.grasped, attempted, is_holding, params.grasped_observation, source=level)
    failed = GraspFailed(names.grasp_failed, attempted, is_holding, params.grasp_ticks,
                         params.grasp_failed_observation, source=level)
    sources = [reached, timeout, grasped, failed]
    for source in sources:
        # a modality no level of this graph observes goes to the scheduler's caller (a sink)
        graph.add_event_source(level, source, to_caller=source.modality not in graph.ports())
    # a new goal re-arms goal reached and the timeout; the grasp events follow the grasp itself
    # (the command and the holding flag), so a goal written while the hand holds its object does
    # not report the same grasp again
    target.listeners.extend([reached, timeout])
    return names
