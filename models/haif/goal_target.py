"""The controller's writable goal-set target: one `GoalSet` spread over the level's attractors.

`write(goal)` sets, in one place, every force a goal set drives: the end-effector attractor
(position and orientation components, each with its gain), the seven joint attractors (a NaN
joint is free: gain 0), the base-pose goal (position, heading or face-the-goal, each with its
gain) and the gripper command (a clamped variable the action reader reads). A goal that differs
from the current one re-arms the level's event sources (goal reached, timeout, grasp events),
so a new goal close to the old one is reported again; writing the same goal again (a level above
that runs every tick) changes nothing.
"""
from __future__ import annotations

import numpy as np

from fg_engine.angles import wrap_float
from fg_engine.continuous import Attractor, Clamped
from models.goals import GoalSet
from models.haif.base import HeadingGoal


def _entries(value) -> list[float]:
    """A term's numbers as Python floats (terms hold a few: Python's comparisons beat numpy's calls)."""
    return value.tolist() if isinstance(value, np.ndarray) else np.ravel(value).tolist()


def _same_term(a, b) -> bool:
    """Equal entry by entry, NaN equal to NaN (np.array_equal(a, b, equal_nan=True))."""
    if a is None or b is None:
        return a is b
    x, y = _entries(a), _entries(b)
    return len(x) == len(y) and all(u == v or (u != u and v != v) for u, v in zip(x, y))


def _close_term(a, b, tolerance: float) -> bool:
    """NaN at the same entries, and every other difference within `tolerance` (a difference of
    NaN, both the same infinity, agrees)."""
    if a is None or b is None:
        return a is b
    x, y = _entries(a), _entries(b)
    if len(x) != len(y):
        return False
    for u, v in zip(x, y):
        if (u != u) != (v != v):
            return False
        difference = u - v
        if not (abs(difference) <= tolerance or difference != difference):
            return False
    return True


def same_target(a: GoalSet, b: GoalSet, tolerance: float = 1e-3) -> bool:
    """Whether b asks for what a asks, up to `tolerance` (m, rad, gain units): a level above whose
    belief sharpens a little each tick writes a slightly different average every tick, and that
    must not count as a new goal (it would re-arm goal reached for ever)."""
    terms = ("ee_position", "ee_orientation", "base_position", "joints")
    if any(not _close_term(getattr(a, t), getattr(b, t), tolerance) for t in terms):
        return False
    if (a.base_heading is None) != (b.base_heading is None) or a.face_goal != b.face_goal:
        return False
    if a.base_heading is not None and abs(wrap_float(a.base_heading - b.base_heading)) > tolerance:
        return False
    deadband = lambda g: 0.0 if abs(g) < GRIPPER_DEADBAND else (1.0 if g > 0 else -1.0)   # noqa: E731
    return (deadband(a.gripper) == deadband(b.gripper)
            and all(abs(u - v) <= tolerance + 0.05 * abs(u) for u, v in zip(a.gains.as_tuple(), b.gains.as_tuple())))


def same_goal(a: GoalSet, b: GoalSet) -> bool:
    """Term-by-term equality (NaN joints equal NaN)."""
    return (all(_same_term(getattr(a, name), getattr(b, name))
                for name in ("ee_position", "ee_orientation", "base_position", "base_heading", "joints"))
            and a.face_goal == b.face_goal and a.gripper == b.gripper and a.gains == b.gains
            and a.tolerance == b.tolerance)


GRIPPER_DEADBAND = 0.5


class GoalTarget:
    """ee_goal: Attractor (7,) over the ee pose belief (mask all True; its weights carry the gains);
    joint_goals: one Attractor (1,) per arm joint; base_goal: HeadingGoal or None (fixed base);
    gripper: Clamped (dim 1) holding the gripper command; ee_belief: the ee PoseBelief (the
    orientation goal's sign is chosen nearest to it: q and -q are one rotation)."""

    def __init__(self, ee_goal: Attractor, joint_goals: list[Attractor], base_goal: HeadingGoal | None,
                 gripper: Clamped, ee_belief) -> None:
        self.ee_goal, self.joint_goals, self.base_goal = ee_goal, list(joint_goals), base_goal
        self.gripper, self.ee_belief = gripper, ee_belief
        self.goal = GoalSet()
        self.revision = 0                  # how many different goals were written
        self.grasp_commanded = False       # from a grasp (> 0) until a release (< 0); 0 keeps it
        self.listeners: list = []          # event sources re-armed on a new goal (objects with reset())
        self._apply(self.goal)

    def write(self, goal: GoalSet) -> bool:
        """Make `goal` the controller's goal set (its forces follow every change); True, and the
        events re-armed, when it asks for something new (beyond `same_target`'s tolerance)."""
        if not isinstance(goal, GoalSet):
            raise TypeError(f"goal target takes a GoalSet, got {type(goal).__name__}")
        if same_goal(goal, self.goal):
            return False
        new = not same_target(goal, self.goal)
        self.goal = goal
        self.revision += 1
        self._apply(goal)
        if new:
            self.rearm()
        return new

    def rearm(self) -> None:
        """Re-arm the events that follow goals (goal reached, timeout)."""
        for listener in self.listeners:
            listener.reset()

    def _apply(self, goal: GoalSet) -> None:
        gains = goal.gains
        ee = self.ee_goal
        ee.gain = 1.0
        ee.weights[:] = 0.0
        if goal.ee_position is not None:
            ee.setpoint[:3], ee.weights[:3] = goal.ee_position, gains.ee
        if goal.ee_orientation is not None:
            q = np.array(goal.ee_orientation)
            ee.setpoint[3:] = -q if float(q @ self.ee_belief.mean[0, 3:]) < 0.0 else q
            ee.weights[3:] = gains.ee_orientation
        for j, attractor in enumerate(self.joint_goals):
            angle = np.nan if goal.joints is None else goal.joints[j]
            attractor.gain = 0.0 if np.isnan(angle) else gains.joints
            attractor.setpoint[0] = 0.0 if np.isnan(angle) else angle
        if self.base_goal is not None:
            self._apply_base(goal)
        # an averaged command below GRIPPER_DEADBAND in size is "keep": the robot releases on any
        # negative command, so a sliver of belief in a release step must not drop what it holds
        command = goal.gripper if abs(goal.gripper) >= GRIPPER_DEADBAND else 0.0
        self.gripper.mean[0, 0] = command
        if command > 0.0:
            self.grasp_commanded = True
        elif command < 0.0:
            self.grasp_commanded = False

    def _apply_base(self, goal: GoalSet) -> None:
        base, gains = self.base_goal, goal.gains
        base.gain, base.face_goal, base.final_heading = 1.0, False, None
        base.mask[:] = 0.0
        if goal.base_position is not None:
            base.target[:], base.mask[:2] = goal.base_position, gains.base
            base.setpoint[:2] = goal.base_position
            if goal.face_goal:
                base.face_goal, base.fresh, base.mask[2] = True, True, gains.heading
        if goal.base_heading is not None:
            base.setpoint[2], base.mask[2] = goal.base_heading, gains.heading
            if goal.base_position is not None:          # a pose: drive there facing it, then turn
                base.final_heading, base._arrived, base._backing = goal.base_heading, False, False
