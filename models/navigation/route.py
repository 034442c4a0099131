"""The route the base follows: waypoints from A*, the active one, Move-done and stall tests.

Plain Python state of the navigation level (its observation factor owns one): `plan` runs A* from
the base pose to the goal, `observe(pose)` advances the active waypoint (reached within
`pass_radius`, or skipped when a later waypoint is in line of sight and nearer the goal), tells when
Move is done (within 0.8 m and 0.3 rad of the goal pose, HAB_REFERENCE.md) and replans when the
distance to the active waypoint has not shrunk by `min_progress` within `stall_ticks` observations.
A goal the planner cannot join to the base (a passage narrower than its margin) is planned on the
`fallback` planner (built on first use), and only then, failing that too, driven to straight.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from fg_engine.angles import wrap_float
from models.navigation.astar import GridPlanner, NoPathError
from models.navigation.waypoints import plan_waypoints
from models.planar import planar_distance


@dataclass(frozen=True)
class MoveTolerance:
    """Move is done within `position` metres and `heading` radians of the goal pose (seed paper)."""

    position: float = 0.8
    heading: float = 0.3


@dataclass(frozen=True)
class RouteRules:
    """pass_radius (m): a waypoint counts as reached this close; stall_ticks, min_progress (m): replan
    when the active waypoint has not come min_progress closer within stall_ticks observations."""

    pass_radius: float = 0.35
    stall_ticks: int = 90
    min_progress: float = 0.05
    tolerance: MoveTolerance = MoveTolerance()


class Route:
    """waypoints (m, 2) world; goal (3,) x, y, heading (NaN heading: any heading); active index."""

    def __init__(self, planner: GridPlanner, rules: RouteRules = RouteRules(), max_waypoints: int = 32,
                 fallback: Callable[[], GridPlanner] | None = None) -> None:
        self.planner, self.rules = planner, rules
        self._make_fallback, self._fallback = fallback, None
        #: a longer plan keeps its first max_waypoints points and is replanned at the last of them
        self.max_waypoints = int(max_waypoints)
        self.truncated = False
        self.goal: np.ndarray | None = None
        self.waypoints = np.zeros((0, 2))
        self.active = 0
        self.replans = 0
        #: bumped by every new goal and every plan (the level resets its prior on a change)
        self.revision = 0
        self.failed = False          # the last plan found no path
        self._best = np.inf
        self._since_best = 0
        self._point_list: list[list[float]] = []
        self._points_of: np.ndarray | None = None      # the waypoints array _point_list was made from

    # --- goal and plan ---------------------------------------------------------------------------
    def set_goal(self, goal: np.ndarray | None) -> bool:
        """A new goal pose (3,) (NaN heading = any), or None for no goal. Returns whether it changed
        (a changed goal is planned at the next observation)."""
        if goal is None:
            changed = self.goal is not None
            self.goal, self.waypoints = None, np.zeros((0, 2))
            self.revision += changed
            return changed
        goal = np.asarray(goal, float).reshape(3)
        if self.goal is not None and np.allclose(goal, self.goal, equal_nan=True):
            return False
        self.goal, self.waypoints = goal, np.zeros((0, 2))
        self.revision += 1
        return True

    def plan(self, pose: np.ndarray) -> None:
        """A* from the base position to the goal; waypoints exclude the start cell (the base is
        already there) and end at the goal position itself when it is traversable."""
        self.active, self._best, self._since_best = 0, np.inf, 0
        self.revision += 1
        for planner in self._planners():
            try:
                points = plan_waypoints(planner, pose[:2], self.goal[:2])
                break
            except NoPathError:
                continue
        else:
            self.failed, self.waypoints = True, self.goal[None, :2].copy()
            return
        self.failed = False
        points = points[1:] if len(points) > 1 else points
        if planner.space.is_traversable(self.goal[:2]):
            points[-1] = self.goal[:2]
        self.truncated = len(points) > self.max_waypoints
        self.waypoints = points[: self.max_waypoints]
        self.waypoints.setflags(write=False)        # replaced by the next plan, never edited (_points)

    def set_fallback(self, fallback: Callable[[], GridPlanner] | None) -> None:
        """A new factory for the fallback planner (None: none); the next plan builds it anew."""
        self._make_fallback, self._fallback = fallback, None

    def _planners(self):
        yield self.planner
        if self._make_fallback is not None:
            if self._fallback is None:
                self._fallback = self._make_fallback()
            yield self._fallback

    # --- progress --------------------------------------------------------------------------------
    def _points(self) -> list[list[float]]:
        """The waypoints as Python floats, converted once per plan (read every tick)."""
        if self._points_of is not self.waypoints:
            self._point_list, self._points_of = self.waypoints.tolist(), self.waypoints
        return self._point_list

    @property
    def has_plan(self) -> bool:
        return len(self.waypoints) > 0

    def done(self, pose: np.ndarray) -> bool:
        """Within the Move tolerance of the goal pose."""
        if self.goal is None:
            return False
        tol = self.rules.tolerance
        if planar_distance(self.goal, float(pose[0]), float(pose[1])) > tol.position:
            return False
        heading = float(self.goal[2])
        return math.isnan(heading) or abs(wrap_float(float(pose[2]) - heading)) <= tol.heading

    def near_goal(self, pose: np.ndarray) -> bool:
        """Within the Move tolerance's distance of the goal position (False without a goal)."""
        return self.goal is not None and (planar_distance(self.goal, float(pose[0]), float(pose[1]))
                                          <= self.rules.tolerance.position)

    def observe(self, pose: np.ndarray) -> int:
        """Advance on the base pose (3,); plans a new goal or replans a stalled route first.
        Returns the active waypoint index (len(waypoints) - 1 at most)."""
        pose = np.asarray(pose, float)
        if self.goal is None:
            return 0
        if not self.has_plan:
            self.plan(pose)
        x, y, rules = float(pose[0]), float(pose[1]), self.rules
        points = self._points()
        last = len(points) - 1
        while self.active < last and planar_distance(points[self.active], x, y) <= rules.pass_radius:
            self.active += 1
        distance = planar_distance(points[self.active], x, y)
        if self.truncated and self.active == last and distance <= rules.pass_radius:
            self.plan(pose)                      # the far part of a long plan, from here
            return self.active
        if distance < self._best - rules.min_progress:
            self._best, self._since_best = distance, 0
        else:
            self._since_best += 1
        # turning on the spot at the goal is not a stall
        if self._since_best >= rules.stall_ticks and not self.near_goal(pose):
            self.replans += 1
            self.plan(pose)
        return self.active
