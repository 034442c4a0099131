"""The `navigation` level: the active waypoint of an A* route as a categorical state.

    handles = declare_navigation(model, planner=GridPlanner(FreeSpace(facts.floor)), parent="skill",
                                 arrived_port="skill.arrived")
    link_navigation_goal(model, task_skill_control, goals, handles)   # (n_actions, 3), NaN rows: none
    # each tick: graph.observe(handles.pose_port, obs["base_pose"]); the goal link of
    # handles.goal_table (one GoalSet per state, rewritten in place on every plan) drives the base

States of `<level>.waypoint`: wp0 .. wp{K-1} (drive to waypoint k, facing it), `align` (within
0.8 m of the goal: turn to its heading), `arrived` (Move done: within 0.8 m and 0.3 rad), `idle`
(no goal). Each tick the base pose enters through the port `<level>.base_pose`; the observation
factor advances the route (models.navigation.route) and observes the state it implies with
likelihood A = (1 - eps) I + eps / (n - 1) off the diagonal; the transition B moves wp_k to the
next state with probability `advance` (idle and arrived stay), mixed with `jump` times uniform.
A new goal or a replan resets the prior to uniform (the old progress says nothing about the new
route), so q = normalise(B q . A[o]) at every other run. The level runs when o or the route
changes (and on the two steps after): on an unchanged o the belief is at its fixed point. On
entering `arrived` the level emits Event(arrived_port, arrived_observation) (the port must
already be declared on a level above: declare the levels top-down).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from fg_engine import Event, Graph, Link, Model, Observed
from fg_engine.clocks import WhenChanged
from fg_engine.discrete import WhenBelief
from fg_engine.discrete.factors import StatePrior, TableFactor
from fg_engine.discrete.tensors import log_stable
from fg_engine.errors import ObservationError, ShapeError
from fg_engine.finite import all_finite
from fg_engine.variables import Categorical, Control
from models.goals import GoalSet
from models.navigation.astar import GridPlanner
from models.navigation.route import Route, RouteRules
from models.skills.model_binding import as_model

#: the arm configuration held while driving (habitat's Fetch rest pose, HAB_REFERENCE.md)
ARM_REST = np.array([-0.45, -1.08, 0.1, 0.935, -0.001, 1.573, 0.005])


def waypoint_states(max_waypoints: int) -> list[str]:
    return [f"wp{k}" for k in range(max_waypoints)] + ["align", "arrived", "idle"]


def navigation_transition(max_waypoints: int, advance: float, jump: float) -> np.ndarray:
    """B[s', s] over waypoint_states: wp_k -> next with probability `advance`, align -> arrived,
    arrived and idle absorbing; mixed with `jump` times uniform, so that an observation can move
    the belief past skipped waypoints (it must outweigh eps of the likelihood)."""
    n = max_waypoints + 3
    B = np.zeros((n, n))
    for s in range(max_waypoints + 1):               # wp0 .. wp{K-1}, align
        B[s, s], B[s + 1, s] = 1.0 - advance, advance
    B[n - 2, n - 2] = B[n - 1, n - 1] = 1.0
    return (1.0 - jump) * B + jump / n


def progress_likelihood(n: int, eps: float) -> np.ndarray:
    """A[o, s] = 1 - eps on the diagonal, eps / (n - 1) elsewhere."""
    return np.full((n, n), eps / (n - 1)) + np.eye(n) * (1.0 - eps - eps / (n - 1))


class WaypointProgress(TableFactor, Observed):
    """Observation factor on `waypoint`: datum the base pose (3,) x, y, yaw; message ln A[o(pose)]."""

    kind = "likelihood"

    def __init__(self, name: str, port: str, waypoint: Categorical, route: Route, prior: StatePrior,
                 goal_table: list[GoalSet], arm_joints: np.ndarray, eps: float, level: str) -> None:
        super().__init__(name, (waypoint,), level)
        self.port, self.route, self.prior, self.goal_table = port, route, prior, goal_table
        self.arm_joints = arm_joints
        self.max_waypoints = waypoint.size - 3
        self.log_A = log_stable(progress_likelihood(waypoint.size, eps))
        self.outcome: int | None = None
        self._log: np.ndarray | None = None
        self._plan_id = None

    @property
    def has_datum(self) -> bool:
        return self._log is not None

    def observe(self, value) -> None:
        pose = np.asarray(value, float).reshape(-1)
        if pose.shape != (3,) or not all_finite(pose):
            raise ObservationError(f"port {self.port!r} takes a finite base pose (x, y, yaw), got {value!r}")
        route = self.route
        active = route.observe(pose)
        plan_id = route.revision
        if plan_id != self._plan_id:                 # a new goal or a (re)plan
            self._plan_id = plan_id
            self.prior.reset(np.full(self.prior.variable.size, 1.0 / self.prior.variable.size))
            self.rewrite_goals()
        self.outcome = self.state_of(pose, active)
        self._log = self.log_A[self.outcome]
        self.version += 1

    def state_of(self, pose: np.ndarray, active: int) -> int:
        K = self.max_waypoints
        if self.route.goal is None:
            return K + 2
        if self.route.done(pose):
            return K + 1
        if self.route.near_goal(pose):
            return K
        return min(active, K - 1)

    def rewrite_goals(self) -> None:
        """goal_table rows for the current route, in place (rows past the route repeat its end)."""
        route, K = self.route, self.max_waypoints
        rest = dict(joints=self.arm_joints)
        if route.goal is None or not route.has_plan:
            rows = [GoalSet(**rest)] * (K + 3)
        else:
            goal_xy, heading = route.goal[:2], route.goal[2]
            turn = GoalSet(base_position=goal_xy, base_heading=None if np.isnan(heading) else heading, **rest)
            drive = [GoalSet(base_position=waypoint, face_goal=True, **rest) for waypoint in route.waypoints[:K]]
            drive += drive[-1:] * (K - len(drive))      # the rows past the route: its last one, the same object
            rows = drive + [turn, turn, GoalSet(**rest)]
        self.goal_table[:] = rows

    def log_table(self) -> np.ndarray | None:
        return self._log


class NavigationGoalLink(Link):
    """Top-down: the goal pose of the most probable action of `control` (goals (n_actions, 3),
    NaN x for "no navigation") becomes the route's goal each time the control's level runs, and
    its arm posture (arms (n_actions, 7), or None: the level's own) the arm's goal while driving."""

    def __init__(self, name: str, control: Control, goals: np.ndarray, handles: "NavigationHandles",
                 arms: np.ndarray | None = None) -> None:
        super().__init__(name, control.level, handles.level)
        goals = np.asarray(goals, float)
        if goals.shape != (control.size, 3):
            raise ShapeError(f"navigation goal link from {control.name!r}: goals must be ({control.size}, 3), "
                             f"got {goals.shape}")
        if arms is not None:
            arms = np.asarray(arms, float)
            if arms.shape != (control.size, len(handles.progress.arm_joints)):
                raise ShapeError(f"navigation goal link from {control.name!r}: arm postures must be "
                                 f"({control.size}, {len(handles.progress.arm_joints)}), got {arms.shape}")
        self.control, self.goals, self.handles, self.arms = control, goals, handles, arms

    def reads(self) -> str:
        return self.control.name

    def writes(self) -> str:
        return self.handles.waypoint.name

    def propagate(self, graph: Graph) -> None:
        k = int(np.argmax(self.control.probs))
        row = self.goals[k]
        progress = self.handles.progress
        if self.arms is not None and not np.array_equal(self.arms[k], progress.arm_joints):
            progress.arm_joints = self.arms[k]
            progress.rewrite_goals()
        self.handles.route.set_goal(None if np.isnan(row[0]) else row)


@dataclass
class NavigationHandles:
    """What declare_navigation made: the level name, the state, the observation factor and its
    port, the route, and the goal-set table (one GoalSet per state of `waypoint`) to link down."""

    level: str
    waypoint: Categorical
    progress: WaypointProgress
    route: Route
    goal_table: list[GoalSet]

    @property
    def pose_port(self) -> str:
        return self.progress.port


def declare_navigation(model_or_graph: Model | Graph, planner: GridPlanner, *, level: str = "navigation",
                       parent: str | None = None, rules: RouteRules = RouteRules(), max_waypoints: int = 32,
                       advance: float = 0.1, jump: float = 0.01, eps: float = 1e-4, arm_joints: np.ndarray = ARM_REST,
                       arrived_port: str | None = None, arrived_observation: int = 0,
                       fallback: Callable[[], GridPlanner] | None = None) -> NavigationHandles:
    """Declare the level on `planner`'s free space (`fallback`: Route's); see the module docstring.
    Its clock runs it when the observed state or the route's revision changes (and twice more):
    fed every step, its belief sits at a fixed point in between."""
    m = as_model(model_or_graph)
    route = Route(planner, rules, max_waypoints, fallback)
    table: list[GoalSet] = []
    data = lambda: (progress.outcome, route.revision)        # noqa: E731  (progress: declared below)
    with m.level(level, clock=WhenChanged(data), parent=parent):
        states = waypoint_states(max_waypoints)
        waypoint = m.categorical(f"{level}.waypoint", states, prior=np.eye(len(states))[-1])
        m.transition(waypoint, given=(waypoint,), table=navigation_transition(max_waypoints, advance, jump))
        prior = m.graph.factors[f"D[{waypoint.name}]"]
        progress = m.add_factor(WaypointProgress(f"A[{level}.base_pose]", f"{level}.base_pose", waypoint, route,
                                                 prior, table, np.asarray(arm_joints, float), eps, level))
        progress.rewrite_goals()
        if arrived_port is not None:
            m.emit(WhenBelief(waypoint, ["arrived"], 0.9, Event(arrived_port, arrived_observation, source=level)))
    return NavigationHandles(level, waypoint, progress, route, table)


def link_navigation_goal(model_or_graph: Model | Graph, control: Control, goals: np.ndarray,
                         handles: NavigationHandles, name: str | None = None,
                         arms: np.ndarray | None = None) -> NavigationGoalLink:
    """Declare the goal link from `control` (a level above) to the navigation level (arms: the arm
    posture of each action while driving, see NavigationGoalLink)."""
    m = as_model(model_or_graph)
    link = NavigationGoalLink(name or f"{control.name}->{handles.level}.goal", control, goals, handles, arms)
    return m.graph.add_link(link)
