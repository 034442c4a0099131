"""When a skill step ends: the classical equivalent of the controller's events.

A step of models.skills.steps ends on its `ends_on` signal and fails on its `fails_on` signals:
- GOAL_REACHED: every term of the step's goal set is within tolerance (ee position, ee orientation,
  base position, explicit base heading, fixed joints; a grasp command needs the hand holding, a
  release command the hand empty) for `reached_ticks` consecutive ticks;
- GRASPED: the observation's is_holding reads 1;
- ARRIVED: the Move-done rule of the route (a callable on the base pose);
- GRASP_FAILED: the ee has been at its goal position for `grasp_ticks` ticks and nothing is held
  (here a branch fails a step, as its failures do: the baseline takes no detours);
- TIMEOUT: `timeout_ticks` ticks in the step, or (steps that end on goal reached or grasped) no
  fall of the summed goal error by `min_progress` within `stall_ticks` ticks.
The rule's numbers are a models.haif.events.EventParams; the agent uses the active-inference
agent's own (models.agent.hierarchy.AGENT_EVENTS).
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Callable

import numpy as np

from fg_engine.angles import wrap

from models import quaternion as quat
from models.haif.events import EventParams
from models.goals import GoalSet
from models.skills.steps import Signal, Step


class Outcome(Enum):
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"


#: the step-advance rule's tolerances (m, rad) and tick counts (30 ticks a second) are the
#: active-inference controller's own event parameters: both agents advance steps by one rule
AdvanceRule = EventParams


@dataclass(frozen=True)
class Reading:
    """The sensed state one tick: ee position (3,) and w-x-y-z orientation (4,) (the IK model's
    forward kinematics of the observation), base pose (3,) x, y, yaw, arm angles (7,), holding."""

    ee_position: np.ndarray
    ee_orientation: np.ndarray
    base_pose: np.ndarray
    joints: np.ndarray
    holding: bool




def goal_errors(goal: GoalSet, reading: Reading) -> dict[str, float]:
    """Error of each term the goal set has: metres for positions, radians for angles (the largest
    fixed joint's)."""
    errors = {}
    if goal.ee_position is not None:
        errors["ee"] = float(np.linalg.norm(reading.ee_position - goal.ee_position))
    if goal.ee_orientation is not None:
        errors["orientation"] = float(quat.angle_between(reading.ee_orientation, goal.ee_orientation))
    if goal.base_position is not None:
        errors["base"] = float(np.linalg.norm(reading.base_pose[:2] - goal.base_position))
    if goal.base_heading is not None:
        errors["heading"] = float(abs(wrap(reading.base_pose[2] - goal.base_heading)))
    if goal.joints is not None and not np.isnan(goal.joints).all():
        fixed = ~np.isnan(goal.joints)
        errors["joints"] = float(np.max(np.abs(wrap(reading.joints[fixed] - goal.joints[fixed]))))
    return errors


def goal_met(goal: GoalSet, reading: Reading, rule: AdvanceRule) -> bool:
    """Whether every term is within its tolerance and the hand is as the gripper command asks."""
    tolerance = {"ee": rule.ee_tolerance, "orientation": rule.orientation_tolerance, "base": rule.base_tolerance,
                 "heading": rule.heading_tolerance, "joints": rule.joint_tolerance}
    if goal.gripper > 0 and not reading.holding or goal.gripper < 0 and reading.holding:
        return False
    return all(error <= tolerance[term] * goal.tolerance for term, error in goal_errors(goal, reading).items())


class StepMonitor:
    """Judges one step tick by tick: `update(reading)` -> Outcome. arrived(base_pose) -> bool is the
    Move-done rule (needed by steps that end on ARRIVED)."""

    def __init__(self, step: Step, rule: AdvanceRule = AdvanceRule(),
                 arrived: Callable[[np.ndarray], bool] | None = None) -> None:
        if step.ends_on is Signal.ARRIVED and arrived is None:
            raise ValueError(f"step {step.name!r} ends on arrival but no Move-done rule was given")
        self.step, self.rule, self.arrived = step, rule, arrived
        self.ticks = 0
        self._met_for = 0
        self._at_object_for = 0
        self._best, self._since_best = np.inf, 0

    def update(self, reading: Reading) -> Outcome:
        self.ticks += 1
        step, rule = self.step, self.rule
        if self._ended(reading):
            return Outcome.DONE
        # a branch is a detour the classical sequence does not take: there it fails the step
        if Signal.GRASP_FAILED in step.leaves_on() and self._grasp_failed(reading):
            return Outcome.FAILED
        timed_out = Outcome.DONE if step.ends(Signal.TIMEOUT) else Outcome.FAILED
        if self.ticks >= rule.timeout_ticks:
            return timed_out
        stalls = Signal.TIMEOUT in step.leaves_on() or (step.ends(Signal.TIMEOUT) and step.ends_on is not Signal.TIMEOUT)
        if stalls and step.ends_on in (Signal.GOAL_REACHED, Signal.GRASPED):
            total = sum(goal_errors(step.goal, reading).values())
            if total < self._best - rule.min_progress:
                self._best, self._since_best = total, 0
            else:
                self._since_best += 1
            if self._since_best >= rule.stall_ticks:
                return timed_out
        return Outcome.RUNNING

    def _ended(self, reading: Reading) -> bool:
        ends = self.step.ends_on
        if ends is Signal.GRASPED:
            return reading.holding
        if ends is Signal.ARRIVED:
            return bool(self.arrived(reading.base_pose))
        if self.step.ends(Signal.GOAL_REACHED):
            self._met_for = self._met_for + 1 if goal_met(self.step.goal, reading, self.rule) else 0
            return self._met_for >= self.rule.reached_ticks
        return False

    def _grasp_failed(self, reading: Reading) -> bool:
        goal = self.step.goal
        at = (goal.ee_position is not None
              and np.linalg.norm(reading.ee_position - goal.ee_position) <= self.rule.ee_tolerance)
        self._at_object_for = self._at_object_for + 1 if at and not reading.holding else 0
        return self._at_object_for >= self.rule.grasp_ticks
