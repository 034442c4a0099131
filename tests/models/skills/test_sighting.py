"""A pick's goals follow its object when the goal sensors see it elsewhere (models.skills.sighting)."""
import numpy as np
import pytest

from fg_engine import Event, Model, Scheduler
from models.pick_place import default_approaches
from models.skills.catalog import DoorClosing, SkillCatalog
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


def test_a_door_close_is_rebuilt_for_the_angle_its_handle_is_seen_at():
    """The fridge door swings on after the open lets go: the close's grasp follows the handle that
    the Close stage's start sensor sees, before the hand holds it; the steps stay the same."""
    from models.agent.facts import ArticulationFacts, JointKind
    from models.skills.articulation import close_door, door_arc

    door = ArticulationFacts("fridge_door", JointKind.HINGE, axis=[0, 0, 1], anchor=[1.0, 2.0, 0.9],
                             handle=[1.6, 2.0, 1.3], front=[0, -1, 0], q=0.0, open_at=1.42, closed_at=0.15,
                             upper=2.36)
    m = Model("agent")
    u = declare_task_stub(m, second="close_fridge_door")
    build = lambda q: close_door("close_fridge_door", door, q, arc=door_arc(q, 5))   # noqa: E731
    skills = [move("move_to_pick_0"), build(2.2)]
    catalog = SkillCatalog(skills, {}, [], np.full((2, 3), np.nan), np.stack([ARM_REST] * 2), np.zeros((0, 3)),
                           np.zeros((0, 3)), {"close_fridge_door": DoorClosing(door, 2.2, build)})
    handles = declare_skills(m, skills, parent="task", report=lambda name, ok: [],
                             signals=SignalPorts.for_controller("whole_body", "skill.arrived"))
    with m.level("whole_body", clock="step", parent="skill"):
        m.categorical("whole_body.stub", 2)
    link_command(m, u, handles)
    port, link = declare_sighting(m, handles, catalog, lambda: default_approaches()[0], "whole_body")
    graph = m.build()
    scheduler = Scheduler(graph)
    scheduler.step()
    graph.observe(port, np.r_[door.handle_at(2.36), door.handle_at(0.0)])      # at the stop, not at 2.2
    u.probs = np.eye(2)[1]
    for lk in graph.links:
        if lk.source == "task":
            lk.propagate(graph)
    scheduler.step([Event(handles.command_port, "close_fridge_door")])
    grasp = handles.goal_table[handles.step.index("close_fridge_door.grasp")]
    assert handles.active() == "close_fridge_door.stand" and link.retargets == 1
    np.testing.assert_allclose(grasp.ee_position, door.handle_at(2.36), atol=1e-9)
    assert catalog.closings["close_fridge_door"].built_for == pytest.approx(2.36)
    first_pull = handles.goal_table[handles.step.index("close_fridge_door.arc_0")]
    np.testing.assert_allclose(first_pull.ee_position, door.handle_at(2.36 * 4 / 5), atol=1e-9)
    for _ in range(3):                                                        # stand, approach, reach
        scheduler.step([Event("whole_body.goal_reached", 0)])
    scheduler.step([Event("whole_body.grasped", 0)])
    assert handles.active() == "close_fridge_door.arc_0"                    # holding it: kept
    graph.observe(port, np.r_[door.handle_at(1.9), door.handle_at(0.0)])
    scheduler.step([Event("whole_body.goal_reached", 0)])
    assert link.retargets == 1
