"""The four discrete levels in one graph (task, pick_place, skill, navigation), wired as the agent
wires them, driven by scripted controller events and a teleported base: the task's choice is the
skill level's state within the same tick, and a drawer episode runs through its stages."""
import numpy as np

from fg_engine import Event, Model, Scheduler
from models.agent.facts import ArticulationFacts, JointKind, TargetFacts, TaskFacts
from models.navigation import FreeSpace, GridPlanner
from models.navigation.level import declare_navigation, link_navigation_goal
from models.occupancy import OccupancyGrid
from models.pick_place import declare_pick_place, default_approaches, link_start, report_exhausted
from models.skills.catalog import skill_catalog
from models.skills.level import SignalPorts, declare_skills, link_approach, link_command
from models.task.level import announce, declare_task
from models.task.structure import from_facts

X = np.array([1.0, 0.0, 0.0])
#: controller events that end each skill's steps, in order (Move ends on the navigation level)
DRAWER = ["goal_reached"] * 3 + ["grasped"] + ["goal_reached"] * 3     # stand, approach, reach, grasp, slide, ...
SIGNALS = {"open_drawer": DRAWER,
           "pick_0": ["goal_reached"] * 4 + ["grasped"] + ["goal_reached"] * 3,     # stand, unfold, pregrasp, reach
           "place_0": ["goal_reached"] * 8,
           "close_drawer": DRAWER}


def _facts() -> TaskFacts:
    occupied = np.zeros((80, 120), bool)
    occupied[:, :3] = occupied[:, -3:] = occupied[:3, :] = occupied[-3:, :] = True
    drawer = ArticulationFacts("drawer", JointKind.SLIDE, axis=-X, anchor=[5.5, 2.0, 0.6], handle=[5.5, 2.0, 0.6],
                               front=-X, q=0.0, open_at=0.4, closed_at=0.1, upper=0.5)
    bowl = TargetFacts("bowl", [5.7, 2.0, 0.55], [1.0, 3.0, 0.8], "drawer", "table", start_inside="drawer")
    return TaskFacts("SetTableLike", OccupancyGrid((0.0, 0.0), 0.05, occupied), (bowl,), (drawer,), ())


def _agent_levels(facts: TaskFacts):
    """The wiring the agent uses, top-down (a port must exist before its emitter is declared)."""
    m = Model("agent")
    structure = from_facts(facts)
    space = FreeSpace(facts.floor)
    task = declare_task(m, structure)
    approaches = default_approaches()
    retry = declare_pick_place(m, approaches, parent="task")
    catalog = skill_catalog(facts, structure, space, approaches)
    skills = declare_skills(m, catalog.skills, parent="pick_place", report=task.outcome_events,
                            retry_port=retry.outcome_port, retried=catalog.retried,
                            signals=SignalPorts.for_controller("whole_body", arrived="skill.arrived"))
    report_exhausted(m, retry, "skill.give_up")
    nav = declare_navigation(m, GridPlanner(space), parent="skill", arrived_port="skill.arrived")
    link_command(m, task.skill, skills)
    link_start(m, task.skill, retry)
    link_approach(m, retry, skills, catalog.builders)
    link_navigation_goal(m, task.skill, catalog.navigation_goals, nav)
    announce(m, task, skills.command_port, retry.outcome_port)
    return m.build(), task, skills, nav, catalog.navigation_goals


def test_a_drawer_episode_through_all_levels():
    graph, task, skills, nav, goals = _agent_levels(_facts())
    scheduler = Scheduler(graph)
    pose = np.array([2.0, 1.0, 0.0])
    started, same_tick = [], []
    for _ in range(30):
        graph.observe(nav.pose_port, pose)
        scheduler.step()
        skill = task.chosen()
        if not started or started[-1] != skill:
            started.append(skill)
            same_tick.append(skills.active().split(".")[0])
        if skill == "wait":
            break
        if skill.startswith("move_to"):
            if nav.route.has_plan:                 # planned from the observed pose: teleport to the goal
                np.testing.assert_allclose(nav.route.goal, goals[task.skill.index(skill)])
                pose = nav.route.goal.copy()
            continue
        for signal in SIGNALS[skill]:
            scheduler.step([Event(f"whole_body.{signal}", 0)])
            if task.chosen() != skill:             # the skill ended; the task chose the next one
                started.append(task.chosen())
                same_tick.append(skills.active().split(".")[0])
    # the SetTable stage order for one drawer: open, pick, place, close; then the task waits
    assert started == ["move_to_pick_0", "open_drawer", "pick_0", "move_to_place_0", "place_0",
                       "move_to_pick_0", "close_drawer", "wait"]
    # in the tick the task chose a skill, the skill level already stands in that skill
    assert same_tick == started
