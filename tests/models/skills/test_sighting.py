"""A pick's goals follow its object when the goal sensors see it elsewhere (models.skills.sighting)."""
import numpy as np

from fg_engine import Event, Model, Scheduler
from models.pick_place import default_approaches
from models.skills.catalog import SkillCatalog
from models.skills.level import SignalPorts, declare_skills, link_command
from models.skills.manipulation import move, pick
from models.skills.posture import ARM_REST
from models.skills.sighting import declare_sighting
from task_stub import declare_task_stub

START, GOAL = np.array([1.0, 2.0, 0.8]), np.array([3.0, 0.0, 0.7])


def _agent():
    m = Model("agent")
    u = declare_task_stub(m)
    approach = default_approaches()[0]
    starts = START[None].copy()
    builders = {"pick_0": lambda a: pick("pick_0", starts[0], 0.0, a)}
    skills = [move("move_to_pick_0"), builders["pick_0"](approach)]
    catalog = SkillCatalog(skills, builders, ["pick_0"], np.full((2, 3), np.nan), np.stack([ARM_REST] * 2),
                           starts, GOAL[None].copy())
    handles = declare_skills(m, skills, parent="task", report=lambda name, ok: [],
                             signals=SignalPorts.for_controller("whole_body", "skill.arrived"))
    with m.level("whole_body", clock="step", parent="skill"):
        m.categorical("whole_body.stub", 2)
    link_command(m, u, handles)
    port, link = declare_sighting(m, handles, catalog, lambda: approach, "whole_body")
    return m.build(), u, handles, catalog, port, link


def _grasp_target(handles):
    return handles.goal_table[handles.step.index("pick_0.grasp")].ee_position


def test_a_knocked_object_moves_its_picks_goals_before_the_grasp_only():
    graph, u, handles, catalog, port, link = _agent()
    scheduler = Scheduler(graph)
    scheduler.step()
    moved = START + np.array([0.12, -0.05, 0.0])
    graph.observe(port, np.r_[moved, GOAL])
    u.probs = np.eye(2)[1]
    for lk in graph.links:
        if lk.source == "task":
            lk.propagate(graph)
    scheduler.step([Event(handles.command_port, "pick_0")])        # the pick begins: its goals follow
    assert handles.active() == "pick_0.stand" and link.retargets == 1
    np.testing.assert_allclose(_grasp_target(handles), moved)
    np.testing.assert_allclose(catalog.starts[0], moved)
    graph.observe(port, np.r_[moved + [0.03, 0.0, 0.0], GOAL])    # within 5 cm: kept
    scheduler.step([Event("whole_body.goal_reached", 0)])
    np.testing.assert_allclose(_grasp_target(handles), moved)
    graph.observe(port, np.r_[moved + [0.3, 0.0, 0.0], GOAL + 1.0])   # another stage's object: ignored
    scheduler.step([Event("whole_body.goal_reached", 0)])
    np.testing.assert_allclose(_grasp_target(handles), moved)
    for port_name in ["goal_reached", "goal_reached", "grasped"]:
        scheduler.step([Event(f"whole_body.{port_name}", 0)])
    assert handles.active() == "pick_0.lift"                       # held: it moves with the hand, kept
    graph.observe(port, np.r_[moved + [0.0, 0.0, 0.2], GOAL])
    scheduler.step([Event("whole_body.goal_reached", 0)])
    np.testing.assert_allclose(_grasp_target(handles), moved)
    assert link.retargets == 1
