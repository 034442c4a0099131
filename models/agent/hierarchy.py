"""The agent's whole generative model, declared into ONE graph, top-down:

    task        the task POMDP (models.task): which skill next, re-planned on every outcome
    pick_place  the retry model (models.pick_place): the approach of the next pick or place
    skill       the active step of the chosen skill's goal sequence (models.skills)
    navigation  A* waypoints to the chosen Move's stand pose (models.navigation)
    whole_body  the HAIF whole-body controller (models.haif), whose ports the robot feeds

Links down: task skill -> skill level's first step (and pick_place's start, navigation's goal);
pick_place approach -> the retried skills' goal rows; skill step and navigation waypoint -> the
controller's goal set (models.skills.goal_link: the waypoint while driving, the skill's step
otherwise); the goal sensors' sighting of the stage's object (a port of the skill level) -> the
goals of its pick (models.skills.sighting). Events up: controller -> skill level (goal reached,
grasped, grasp failed, timeout), navigation arrival -> skill level, skill outcomes -> task level
and pick_place.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine import Graph, Model
from models.agent.facts import TaskFacts
from models.haif.arm import ArmParams
from models.haif.events import EventParams
from models.haif.whole_body import BaseGeometry, WholeBodyHandles, declare_whole_body
from models.kinematics import KinematicChain
from models.navigation import FreeSpace, GridPlanner, clearance_cost
from models.navigation.level import NavigationHandles, declare_navigation, link_navigation_goal
from models.pick_place import (Approach, PickPlaceHandles, declare_pick_place, default_approaches, link_start,
                               report_exhausted)
from models.skills.catalog import SkillCatalog, skill_catalog
from models.skills.goal_link import link_controller_goals
from models.skills.posture import ARM_CARRY, ARM_REST
from models.skills.sighting import declare_sighting
from models.skills.stands import StandCheck, arm_points
from models.skills.level import SignalPorts, SkillHandles, declare_skills, link_approach, link_command
from models.task.level import TaskHandles, announce, declare_task
from models.task.structure import from_facts

CONTROLLER = "whole_body"
PLAN_MARGIN = 0.15            # m of clearance beyond the footprint on planned routes
#: routes prefer this much clearance (m): the folded arm's hand is 0.69 m from the base centre, so a
#: base that turns closer to a wall swings it in; a cell at the planning limit costs 1 + ROUTE_PENALTY
#: * (COMFORT - 0.45) / COMFORT times its length
COMFORT, ROUTE_PENALTY = 0.8, 3.0
#: the controller's goal-reached tolerances in the agent: a stand need not be closer than 0.2 m (the
#: whole body reaches the rest of the way), the hand within 4 cm and 0.15 rad (the magic grasp takes 15 cm);
#: a grasp closes at the object (it is reached open first) and the magic grasp holds within 2 ticks
#: when it takes it, so a refusal is known after EventParams' 10 ticks (30 waited 20 more each time)
AGENT_EVENTS = EventParams(ee_tolerance=0.04, orientation_tolerance=0.15, base_tolerance=0.2, heading_tolerance=0.15)
#: the arm in the agent: the hand's pull saturates at 0.3 m/s, and the joint-velocity action tracks
#: the belief with a P gain of about 8 /s (pi_p dt / (pi_p dt^2 + 3e-3) at 30 Hz; the default 1e-2,
#: about 3 /s, left the sensed arm lagging its belief: pre-grasps took 60-150 ticks, now 13-25)
AGENT_ARM = ArmParams(ee_max_speed=0.3, velocity_precision=3e-3)


@dataclass(frozen=True)
class AgentConfig:
    """retry: the pick & place retry model in the loop (off: every pick and place uses the first
    approach and fails outright); replan: the task level re-plans after a failure (off: failures
    are not reported to it, so the agent gives up at its first failed skill)."""

    retry: bool = True
    replan: bool = True
    approaches: tuple[Approach, ...] = field(default_factory=default_approaches)
    policy_len: int = 2

    def as_dict(self) -> dict:
        return {"retry": self.retry, "replan": self.replan, "approaches": len(self.approaches),
                "policy_len": self.policy_len}


@dataclass(eq=False)
class AgentLevels:
    graph: Graph
    facts: TaskFacts
    task: TaskHandles
    retry: PickPlaceHandles
    skills: SkillHandles
    navigation: NavigationHandles
    controller: WholeBodyHandles
    catalog: SkillCatalog
    sighting_port: str           # [obj_start, obj_goal] (6,): models.skills.sighting


def _successes_only(task: TaskHandles):
    """The skill level's reports without its failures: the task level never hears of a failed skill,
    so it does not re-plan (the skill level rests in its failed state: the agent gives up)."""
    def report(skill: str, success: bool):
        return task.outcome_events(skill, success) if success else []
    return report


def build_agent_graph(facts: TaskFacts, chain: KinematicChain, geometry: BaseGeometry,
                      config: AgentConfig = AgentConfig(), **controller) -> AgentLevels:
    """Declare every level of the agent for the episode described by `facts`.

    controller: declare_whole_body's keyword parameters (arm, base, flow, events)."""
    m = Model("agent")
    structure = from_facts(facts)
    task = declare_task(m, structure, policy_len=config.policy_len)
    retry = declare_pick_place(m, config.approaches, parent="task")
    footprint = FreeSpace(facts.floor)
    boxes = (facts.obstacle_centres, facts.obstacle_halves, facts.obstacle_rotations)
    root = (np.asarray(geometry.root_offset_pos), np.asarray(geometry.root_offset_quat))
    stands = StandCheck(footprint, *boxes, arm_points(chain, ARM_REST, *root))
    place_stands = StandCheck(footprint, *boxes, arm_points(chain, ARM_CARRY, *root))
    catalog = skill_catalog(facts, structure, footprint, config.approaches, stands=stands, place_stands=place_stands)
    controller.setdefault("events", AGENT_EVENTS)
    controller.setdefault("arm", AGENT_ARM)
    events = controller["events"]
    report = task.outcome_events if config.replan else _successes_only(task)
    skills = declare_skills(m, catalog.skills, parent="pick_place", report=report,
                            retry_port=retry.outcome_port if config.retry else None,
                            retried=catalog.retried if config.retry else (),
                            signals=SignalPorts.for_controller(CONTROLLER, arrived="skill.arrived", params=events))
    # routes keep PLAN_MARGIN more clearance than the footprint: the base swings out while it turns
    planning = FreeSpace(facts.floor, margin_cells=PLAN_MARGIN / facts.floor.resolution)
    if config.retry:        # no approach left: the skill level fails the pick or place, the task hears it
        report_exhausted(m, retry, "skill.give_up")
    planner = GridPlanner(planning, clearance_cost(planning, COMFORT, ROUTE_PENALTY))
    # a passage narrower than the margin: planned on the footprint's own free space
    narrow = lambda: GridPlanner(footprint, clearance_cost(footprint, COMFORT, ROUTE_PENALTY))     # noqa: E731
    navigation = declare_navigation(m, planner, parent="skill", arrived_port="skill.arrived", fallback=narrow)
    link_command(m, task.skill, skills)
    link_start(m, task.skill, retry)
    if config.retry:
        link_approach(m, retry, skills, catalog.builders)
    link_navigation_goal(m, task.skill, catalog.navigation_goals, navigation, arms=catalog.navigation_arms)
    controller_handles = declare_whole_body(m.graph, CONTROLLER, CONTROLLER, chain, geometry, parent="navigation",
                                            **controller)
    link_controller_goals(m.graph, skills, navigation, controller_handles)
    approach = retry.approach if config.retry else (lambda: config.approaches[0])
    sighting_port, _ = declare_sighting(m, skills, catalog, approach, CONTROLLER)
    announce(m, task, skills.command_port, retry.outcome_port)
    graph = m.build()
    return AgentLevels(graph, facts, task, retry, skills, navigation, controller_handles, catalog, sighting_port)
