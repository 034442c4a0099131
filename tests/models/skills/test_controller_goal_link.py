"""The composed goal link: the skill's goal while navigation is idle, the waypoint's while moving."""
from types import SimpleNamespace

import numpy as np

from fg_engine import Event, Model, Scheduler
from models.goals import average_goal_sets
from models.haif.goal_target import same_goal
from models.navigation import FreeSpace, GridPlanner
from models.navigation.level import declare_navigation
from models.occupancy import OccupancyGrid
from models.pick_place import Approach
from models.skills.goal_link import link_controller_goals
from models.skills.level import declare_skills
from models.skills.manipulation import move, pick


class RecordingTarget:
    def __init__(self):
        self.written = []

    def write(self, goal):
        self.written.append(goal)
        return True

    def rearm(self):
        pass


def _linked(target):
    """A move and a pick on the skill level, navigation below it, the link into `target`."""
    m = Model("agent")
    skills = declare_skills(m, [move("move_to_pick_0"), pick("pick_0", np.array([3.0, 1.0, 0.8]), 0.0, Approach())])
    nav = declare_navigation(m, GridPlanner(FreeSpace(OccupancyGrid((0.0, 0.0), 0.05, np.zeros((40, 80), bool)))),
                             parent="skill", arrived_port="skill.arrived", max_waypoints=4)
    graph = m.graph
    graph.add_level("whole_body", parent="navigation")
    link_controller_goals(graph, skills, nav, SimpleNamespace(goal=target, level="whole_body", prefix="wb"))
    return graph, skills, nav, target


def test_the_link_writes_the_skill_goal_or_the_waypoint():
    graph, skills, nav, target = _linked(RecordingTarget())
    scheduler = Scheduler(graph)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    assert scheduler.step() == [] and skills.active() == "idle"         # no command yet: idle, silent
    np.testing.assert_allclose(target.written[-1].joints, skills.goal_table[-1].joints)   # the rest posture
    first = np.eye(skills.step.size)[skills.first_state("pick_0")]
    graph.factors[f"D[{skills.step.name}]"].reset(first)                 # what link_command's prior does
    scheduler.step([Event(skills.command_port, "pick_0")])
    assert skills.active() == "pick_0.stand"
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()                                  # navigation idle: the skill's goal
    expected = average_goal_sets(skills.goal_table, skills.step.probs)
    np.testing.assert_allclose(target.written[-1].base_position, expected.base_position)
    np.testing.assert_allclose(target.written[-1].base_position, [3.65, 1.0], atol=1e-3)
    nav.route.set_goal(np.array([3.0, 1.5, 0.0]))     # a move: the active waypoint, arm folded
    for _ in range(2):
        graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
        scheduler.step()
    np.testing.assert_allclose(target.written[-1].base_position, nav.route.waypoints[0], atol=1e-3)
    assert target.written[-1].face_goal and target.written[-1].ee_position is None


class ArmedTarget(RecordingTarget):
    """Writes like the controller's GoalTarget (an equal goal changes nothing) and counts re-arms."""

    def __init__(self):
        super().__init__()
        self.rearms = 0

    def write(self, goal):
        if self.written and same_goal(goal, self.written[-1]):
            return False
        return super().write(goal)

    def rearm(self):
        self.rearms += 1


def test_a_step_entered_again_within_one_tick_rearms_the_controller():
    """A failed skill chosen again in the same tick ends the tick in the step it ended the last one
    in (its first), with the same goal: the link must still re-arm the controller's events, or the
    step's spent timeout leaves it waiting forever."""
    graph, skills, nav, target = _linked(ArmedTarget())
    scheduler = Scheduler(graph)
    first = np.eye(skills.step.size)[skills.first_state("pick_0")]
    graph.factors[f"D[{skills.step.name}]"].reset(first)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step([Event(skills.command_port, "pick_0")])
    for _ in range(3):                                 # standing: the same goal tick after tick, no re-arm
        graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
        scheduler.step()
    assert skills.active() == "pick_0.stand" and target.rearms == 0
    # the skill level's two runs of one tick: into failed, then (chosen again) back into its first
    # step; after each run its links propagate (the goal link among them), then its events poll
    stand, written = skills.step.probs.copy(), len(target.written)
    for probs in (np.eye(skills.step.size)[skills.step.index("pick_0.failed")], stand):
        skills.step.probs[:] = probs
        for link in graph.links:
            if link.source == "skill":
                link.propagate(graph)
        skills.entries.poll(graph)
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step()
    # the link ran after each: the failed skill's rest goal, then the stand again, each a new goal
    # written (which re-arms the controller's events)
    assert skills.active() == "pick_0.stand" and len(target.written) == written + 2
    assert same_goal(target.written[-1], target.written[written - 1]) and target.rearms == 0
    # a step entered again whose goal equals the last one written is re-armed explicitly
    skills.entries.count += 1
    for link in graph.links:
        if link.source == "skill":
            link.propagate(graph)
    assert len(target.written) == written + 2 and target.rearms == 1


def test_a_step_advanced_by_an_event_is_the_goal_that_tick_while_navigation_sleeps():
    graph, skills, nav, target = _linked(ArmedTarget())
    scheduler = Scheduler(graph)
    graph.factors[f"D[{skills.step.name}]"].reset(np.eye(skills.step.size)[skills.first_state("pick_0")])
    for events in ([Event(skills.command_port, "pick_0")], [], [], [], []):
        graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
        scheduler.step(events)
    runs = len(scheduler.free_energy_history["navigation"])
    graph.observe(nav.pose_port, [0.5, 0.5, 0.0])
    scheduler.step([Event("whole_body.goal_reached", 0)])           # the stand reached: unfold
    assert skills.active() == "pick_0.unfold"
    assert len(scheduler.free_energy_history["navigation"]) == runs    # navigation did not run
    assert same_goal(target.written[-1], average_goal_sets(skills.goal_table, skills.step.probs))
    unfold = skills.goal_table[skills.step.index("pick_0.unfold")]
    np.testing.assert_allclose(target.written[-1].joints, unfold.joints, atol=1e-3)
    assert target.written[-1].base_position is None                 # the stand's base goal is gone
