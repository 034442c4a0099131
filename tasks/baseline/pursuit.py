"""Pure pursuit along the navigation route: the Move skill's base command.

The route is models.navigation.route.Route (the same A* waypoints, waypoint advance, stall
replanning and Move-done rule as the active-inference agent's navigation level). Each tick the
base steers at the point `lookahead` metres ahead along the remaining polyline (the longest of
them in line of sight on free floor): curvature
kappa = 2 sin(alpha) / L for the point at bearing alpha and distance L, V = speed (scaled by
cos alpha, and down to the goal), omega = V kappa (at most `max_turn`); a bearing past
`turn_in_place` rad turns on the spot first. Within `stop_radius` of the goal it turns to the
goal's heading. Two rules keep the folded arm (its hand 0.65 m before the base centre) off the
furniture: a Move that starts closer than `turn_clearance` to obstacles backs off first (straight,
until that clear or `backoff` m), and the route's end is approached through a dock point
(`approach` m before the goal along the goal heading). A base that pushes against something the
floor map lacks (no progress for `stuck_ticks` while driving forward) backs off `backoff` m and
the route is planned again.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.navigation import FreeSpace
from fg_engine.angles import wrap
from models.navigation.route import Route
from robots.action import MAX_FORWARD_SPEED, MAX_TURN_RATE


@dataclass(frozen=True)
class PursuitParams:
    lookahead: tuple[float, ...] = (0.6, 0.4, 0.25)
    speed: float = 0.8
    turn_in_place: float = 0.3
    turn_gain: float = 2.0
    max_turn: float = 1.0
    stop_radius: float = 0.25
    slow_radius: float = 1.0
    approach: tuple[float, ...] = (0.6, 0.45, 0.3)
    dock_radius: float = 0.08
    backoff: float = 0.4
    turn_clearance: float = 0.75
    stuck_ticks: int = 30
    backoff_speed: float = 0.25

    def __post_init__(self) -> None:
        if not (self.lookahead and min(self.lookahead) > 0 and 0 < self.speed <= MAX_FORWARD_SPEED and self.turn_gain > 0
                and 0 < self.max_turn <= MAX_TURN_RATE):
            raise ValueError(f"PursuitParams need lookaheads > 0, 0 < speed <= {MAX_FORWARD_SPEED}, "
                             f"turn_gain > 0, 0 < max_turn <= {MAX_TURN_RATE}, got {self}")


def lookahead_point(position: np.ndarray, path: np.ndarray, distance: float) -> np.ndarray:
    """The first point (2,) of the polyline `path` (m, 2) at `distance` from `position` (2,),
    searched from the path's start (the position's projection is the path's first segment); the
    path's end when all of it is closer."""
    previous = np.asarray(position, float)
    for point in np.asarray(path, float):
        if np.linalg.norm(point - position) >= distance:
            # solve |previous + s (point - previous) - position| = distance for s in [0, 1]
            d, f = point - previous, previous - position
            a, b, c = d @ d, 2 * f @ d, f @ f - distance ** 2
            s = (-b + np.sqrt(max(b * b - 4 * a * c, 0.0))) / (2 * a) if a > 0 else 1.0
            return previous + np.clip(s, 0.0, 1.0) * d
        previous = point
    return previous


class PurePursuit:
    """(V, omega) for the base pose (3,) along `route`. Call `start(pose)` when a Move begins
    (after setting the route's goal)."""

    def __init__(self, route: Route, params: PursuitParams = PursuitParams(), space: FreeSpace | None = None) -> None:
        self.route, self.params = route, params
        self.space = space              # the footprint's free space for the lookahead check (default: the route's)
        self._backing_from: np.ndarray | None = None
        self._until_clear = True        # a start's back-off ends once clear; a bump's after `backoff` m
        self._docked = False
        self._anchor, self._pushed = np.full(2, np.inf), 0
        self.bumps = 0                  # bump recoveries so far

    def start(self, pose: np.ndarray) -> None:
        """A new Move: back off first when the base stands too close to furniture to turn and the
        floor behind it is clearer (the folded arm reaches past the footprint)."""
        pose = np.asarray(pose, float)
        space = self.route.planner.space
        behind = pose[:2] - self.params.backoff * np.array([np.cos(pose[2]), np.sin(pose[2])])
        crowded = space.clearance_at(pose[:2]) < self.params.turn_clearance
        clearer_behind = space.clearance_at(behind) > space.clearance_at(pose[:2])
        self._backing_from = pose[:2].copy() if crowded and clearer_behind else None
        self._until_clear, self._docked = True, False
        self._anchor, self._pushed = pose[:2].copy(), 0

    def path(self, pose: np.ndarray, active: int) -> np.ndarray:
        """The polyline (m, 2) still to drive: the route's waypoints from the active one, the last
        replaced by a dock point `approach` m before the goal along its heading (the first distance
        the floor allows) until the base has been within `dock_radius` of it, so the base arrives
        facing its goal heading instead of turning on the spot beside furniture."""
        route, p = self.route, self.params
        remaining = route.waypoints[active:]
        heading = route.goal[2]
        if self._docked or np.isnan(heading) or not p.approach:
            return remaining
        space = route.planner.space
        before = remaining[-2] if len(remaining) > 1 else pose[:2]
        backwards = np.array([np.cos(heading), np.sin(heading)])
        for distance in p.approach:                  # the farthest dock the floor allows
            dock = route.goal[:2] - distance * backwards
            if space.is_traversable(dock) and space.line_of_sight(before, dock):
                break
        else:
            return remaining
        if np.linalg.norm(dock - pose[:2]) <= p.dock_radius:
            self._docked = True
            return remaining
        return np.vstack([remaining[:-1], dock])           # to the dock itself first: no corner cut

    def lookahead(self, position: np.ndarray, path: np.ndarray) -> np.ndarray:
        """The lookahead point (2,): at the first of the `lookahead` distances whose straight line
        from the base stays on the footprint's free floor (a long lookahead cuts a path's corners
        into the furniture it bends round); the shortest when none does."""
        space = self.route.planner.space if self.space is None else self.space
        for distance in self.params.lookahead:
            point = lookahead_point(position, path, distance)
            if space.line_of_sight(position, point):
                return point
        return point

    def command(self, pose: np.ndarray) -> tuple[float, float]:
        route, p = self.route, self.params
        pose = np.asarray(pose, float)
        if self._backing_from is not None:
            space = route.planner.space
            backed = np.linalg.norm(pose[:2] - self._backing_from)
            if (self._until_clear and space.clearance_at(pose[:2]) >= p.turn_clearance) or backed >= p.backoff:
                self._backing_from = None
                if not self._until_clear and route.goal is not None:
                    route.plan(pose)                 # after a bump: a fresh route from here
            else:
                return -p.backoff_speed, 0.0
        forward, turn = self._pursue(pose)
        self._watch(pose, forward)
        return forward, turn

    def _watch(self, pose: np.ndarray, forward: float) -> None:
        """Bump recovery: driven forward for `stuck_ticks` ticks without getting 5 cm from where
        that began (something the floor map lacks is in the way), the base backs off `backoff` m
        and the route is planned again."""
        if forward <= 0.2 or np.linalg.norm(pose[:2] - self._anchor) > 0.05:
            self._anchor, self._pushed = pose[:2].copy(), 0
            return
        self._pushed += 1
        if self._pushed >= self.params.stuck_ticks:
            self._backing_from, self._until_clear = pose[:2].copy(), False
            self._anchor, self._pushed = pose[:2].copy(), 0
            self.bumps += 1

    def _pursue(self, pose: np.ndarray) -> tuple[float, float]:
        route, p = self.route, self.params
        active = route.observe(pose)
        if route.goal is None or not route.has_plan:
            return 0.0, 0.0
        to_goal = float(np.linalg.norm(route.goal[:2] - pose[:2]))
        if to_goal <= p.stop_radius:
            heading = route.goal[2]
            if np.isnan(heading):
                return 0.0, 0.0
            return 0.0, float(np.clip(p.turn_gain * wrap(heading - pose[2]), -p.max_turn, p.max_turn))
        target = self.lookahead(pose[:2], self.path(pose, active))
        offset = target - pose[:2]
        alpha = wrap(np.arctan2(offset[1], offset[0]) - pose[2])
        if abs(alpha) > p.turn_in_place:
            return 0.0, float(np.clip(p.turn_gain * alpha, -p.max_turn, p.max_turn))
        speed = p.speed * np.cos(alpha) * min(1.0, max(to_goal, 0.2) / p.slow_radius)
        distance = max(float(np.linalg.norm(offset)), 1e-6)
        omega = speed * 2.0 * np.sin(alpha) / distance
        return float(speed), float(np.clip(omega, -p.max_turn, p.max_turn))
