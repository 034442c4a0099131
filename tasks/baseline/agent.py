"""The classical baseline: sense, plan, act, with the active-inference agent's navigation and
skills but no inference.

    agent = BaselineAgent()
    agent.reset(obs, info)               # info["facts"]: models.agent.facts.TaskFacts
    action = agent.step(obs)             # (10,) [V, omega, 7 arm velocities, gripper]

Sense: the IK model's state is set from the observation (base pose, arm angles; the ee pose is its
forward kinematics); a pick is built for the object where obs["obj_start"] sees it when it begins.
Plan: the fixed stage-order sequence of skills (tasks.baseline.sequencer). Act: a Move drives the
base by pure pursuit on the A* route with the arm held folded (planned with the agent's wider
margin, or on the footprint's free space where that finds no path); every other step's goal set is
solved by mink's differential IK (tasks.baseline.ik). A step ends by the advance rule
(tasks.baseline.advance, with the active-inference agent's tolerances); a failed step fails its
skill, and the sequencer goes on with the next skill (first approach only: no retry, no recovery).
When the plan is through, the robot holds still.
"""
from __future__ import annotations

import numpy as np

from models.agent.hierarchy import AGENT_EVENTS, PLAN_MARGIN
from models.navigation import FreeSpace, GridPlanner
from models.navigation.route import Route
from models.skills.steps import Signal
from robots.action import make_action
from tasks.baseline.advance import AdvanceRule, Outcome, Reading, StepMonitor
from tasks.baseline.ik import FetchIK, IKParams
from tasks.baseline.pursuit import PurePursuit, PursuitParams
from tasks.baseline.sequencer import PlannedSkill, plan_skills


class BaselineError(RuntimeError):
    """Stepped before reset, or reset without the privileged facts."""


class BaselineAgent:
    name = "baseline"

    def __init__(self, ik: IKParams = IKParams(), pursuit: PursuitParams = PursuitParams(),
                 rule: AdvanceRule = AGENT_EVENTS, sense_radius: float = 0.6) -> None:
        self.ik_params, self.pursuit_params, self.rule, self.sense_radius = ik, pursuit, rule, float(sense_radius)
        self.ik = FetchIK(ik)
        self.plan: list[PlannedSkill] | None = None

    def config(self) -> dict:
        return {"agent": "baseline", "ik": vars(self.ik_params).copy(), "pursuit": vars(self.pursuit_params).copy(),
                "advance": vars(self.rule).copy(), "sense_radius": self.sense_radius,
                "approach": "default_approaches()[0]", "retry": False}

    # --- the agent protocol ----------------------------------------------------------------------
    def reset(self, obs: dict, info: dict) -> None:
        if "facts" not in info:
            raise BaselineError("reset needs info['facts'] (models.agent.facts.TaskFacts)")
        facts = info["facts"]
        # as the active-inference agent: skills on the footprint's free space, routes PLAN_MARGIN wider
        planning = FreeSpace(facts.floor, margin_cells=PLAN_MARGIN / facts.floor.resolution)
        self.wide_planner, self._narrow_planner = GridPlanner(planning), None
        self.route = Route(self.wide_planner)
        footprint = FreeSpace(facts.floor)
        self.footprint = footprint
        self.pursuit = PurePursuit(self.route, self.pursuit_params, footprint)
        self.plan = plan_skills(facts, footprint)
        self.records: list[dict] = []
        self.skill_index = -1
        self.ik.sync(obs)
        self._next_skill(obs)

    def step(self, obs: dict) -> np.ndarray:
        if self.plan is None:
            raise BaselineError("call reset(obs, info) before step(obs)")
        self.ik.sync(obs)
        while self.skill_index < len(self.plan):
            outcome = self.monitor.update(self._reading(obs))
            if outcome is Outcome.RUNNING:
                break
            self._advance(outcome, obs)
        if self.skill_index >= len(self.plan):
            return make_action()
        self.records[-1]["steps"] += 1
        return self._act(obs)

    def skill_records(self) -> list[dict]:
        """{skill, attempts (always 1: no retry), success, steps} per skill begun, and `failed_step`
        (the step that failed) for failed ones."""
        return [dict(r) for r in getattr(self, "records", [])]

    # --- sequencing ------------------------------------------------------------------------------
    @property
    def current(self) -> PlannedSkill:
        return self.plan[self.skill_index]

    @property
    def current_step(self):
        return self.current.skill.steps[self.step_index]

    def _next_skill(self, obs: dict) -> None:
        self.skill_index += 1
        if self.skill_index >= len(self.plan):
            self.route.set_goal(None)
            return
        planned = self._sensed(self.current, obs)
        self.plan[self.skill_index] = planned
        self.records.append({"skill": planned.skill.name, "attempts": 1, "success": False, "steps": 0})
        self.route.planner = self.wide_planner
        self.route.set_goal(planned.navigation_goal)
        if planned.navigation_goal is not None:
            self.pursuit.start(self.ik.base_pose)
        self._start_step(0)

    def _start_step(self, index: int) -> None:
        self.step_index = index
        self.monitor = StepMonitor(self.current_step, self.rule, arrived=self.route.done)

    def _sensed(self, planned: PlannedSkill, obs: dict) -> PlannedSkill:
        """A pick rebuilt for the object where the observation sees it now (obs["obj_start"]: the
        current stage's object), when that is within `sense_radius` of where the facts put it
        (an object in a drawer has moved with the drawer; farther off, the environment's current
        stage is another object's)."""
        if planned.at is None or "obj_start" not in obs:
            return planned
        seen = np.asarray(obs["obj_start"], float)
        if np.linalg.norm(seen - planned.expected) > self.sense_radius:
            return planned
        return PlannedSkill(planned.at(seen), planned.stage, expected=planned.expected, at=planned.at)

    def _advance(self, outcome: Outcome, obs: dict) -> None:
        """A step ended: the next step, or the skill's end (success or failure) and the next skill."""
        if outcome is Outcome.DONE and self.step_index + 1 < len(self.current.skill.steps):
            self._start_step(self.step_index + 1)
            return
        self.records[-1]["success"] = outcome is Outcome.DONE
        if outcome is Outcome.FAILED:
            self.records[-1]["failed_step"] = self.current_step.name
        self._next_skill(obs)

    # --- sensing and acting ----------------------------------------------------------------------
    def _reading(self, obs: dict) -> Reading:
        position, orientation = self.ik.ee_pose()
        return Reading(position, orientation, np.asarray(obs["base_pose"], float), np.asarray(obs["joint"], float),
                       bool(np.asarray(obs["is_holding"]).reshape(-1)[0] > 0.5))

    def _act(self, obs: dict) -> np.ndarray:
        step = self.current_step
        action = self.ik.action(step.goal)
        if step.ends_on is Signal.ARRIVED:             # a Move: the route drives the base, IK holds the arm
            action[0], action[1] = self.pursuit.command(obs["base_pose"])
            if self.route.failed and self.route.planner is self.wide_planner:
                self._plan_narrow(obs["base_pose"])
        return action

    def _plan_narrow(self, pose: np.ndarray) -> None:
        """No route with the wide margin (a passage narrower than it): plan on the footprint's own
        free space instead of the Route's straight-line fallback through the furniture."""
        if self._narrow_planner is None:
            self._narrow_planner = GridPlanner(self.footprint)
        self.route.planner = self._narrow_planner
        self.route.plan(np.asarray(pose, float))


def make_baseline(**options) -> BaselineAgent:
    """The agent table's factory (`--agent baseline`)."""
    return BaselineAgent(**options)
