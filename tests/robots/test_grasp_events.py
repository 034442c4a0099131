"""The controller's grasp events on the simulated Fetch: the robot's `is_holding` reading reaches
the controller level through its observation port (models.binding), the grasp command is the
goal set's gripper term, read as the action's gripper entry; a grasp with no object within the
magic grasp's 0.15 m of the end-effector yields exactly one "grasp failed" event (and no
"grasped"), one with the object within reach exactly one "grasped" (the tick the flag turns) and
no failure (and the robot holds it).
The distances are measured on MuJoCo's own state at the tick of the command. The controller's
level sits under an event-clocked discrete level (fg_engine's DSL) whose likelihood has the
"grasp_failed" modality: the event ticks it and its posterior becomes normalise(D * A[o, :])."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine import Model, Scheduler
from models.binding import ActionReader, ObservationBinding
from models.goals import GoalSet
from models.haif.events import EventParams
from models.haif.whole_body import declare_whole_body
from robot_scenes import add_box, build, rest_ee_position
from robots.grasp import GRASP_RADIUS
from robots.haif import base_geometry

HALF = 0.03                      # cube half size
GRASP_TICK, FAILED_AFTER, TICKS = 10, 4, 20
D = np.array([0.3, 0.7])                 # hand: empty, holding
A = np.array([[0.2, 0.9],                # grasp_failed: ok
              [0.8, 0.1]])               #               failed (the event's observation, 1)


def skill_level() -> Model:
    m = Model("grasping")
    with m.level("skill", clock="event"):
        hand = m.categorical("hand", ["empty", "holding"], prior=D)
        m.likelihood("wb.grasp_failed", of=hand, table=A, outcomes=["ok", "failed"])
    return m


def cube_on_pedestal(offset):
    """A free cube at the rest ee point + offset, resting on a static pillar from the floor."""
    centre = rest_ee_position() + np.asarray(offset, float)

    def scene(spec):
        add_box(spec, "obj_0", centre, (HALF, HALF, HALF), free=True)
        top = centre[2] - HALF
        add_box(spec, "pedestal", (centre[0], centre[1], top / 2), (HALF, HALF, top / 2), rgba=(0.5, 0.5, 0.5, 1))
    return scene


@pytest.mark.parametrize("distance, fails", [(0.10, False), (0.25, True)], ids=["within_reach", "out_of_reach"])
def test_grasp_failed_event_from_the_holding_flag(distance, fails):
    model, data, robot = build(cube_on_pedestal([0.0, distance, 0.0]), graspable=("obj_0",))
    graph = skill_level().build()
    geometry = base_geometry(robot)
    handles = declare_whole_body(graph, "whole_body", "wb", robot.arm_chain(), geometry, parent="skill",
                                 events=EventParams(grasp_ticks=FAILED_AFTER))
    binding = ObservationBinding(graph, handles.sensors())
    reader = ActionReader(graph, handles.actions, geometry.wheel_radius, geometry.wheel_separation)
    scheduler = Scheduler(graph)
    handles.reset(robot.observe())
    hold = robot.observe()["joint"]                                       # the arm holds where it is
    hand, failed, grasped, gap, grippers = graph.variables["hand"], [], [], None, []
    for tick in range(TICKS):
        obs = robot.observe()
        if tick == GRASP_TICK:
            gap = float(np.linalg.norm(data.body("obj_0").xipos - obs["ee_pos"]))
        handles.write_goal(GoalSet(joints=hold, gripper=1.0 if tick >= GRASP_TICK else 0.0))
        binding.feed(obs)
        events = scheduler.step()
        failed += [(tick, event.observation) for event in events if event.modality == handles.events.grasp_failed]
        grasped += [tick for event in events if event.modality == handles.events.grasped]
        action = reader.read()
        grippers.append(action[9])
        robot.step(action)
    assert grippers == [0.0] * GRASP_TICK + [1.0] * (TICKS - GRASP_TICK)   # the goal set's gripper term
    assert grasped == ([] if fails else [GRASP_TICK + 1])               # the flag is read the tick after
    assert (gap > GRASP_RADIUS) is fails                                # the scene is what the case claims
    assert (robot.held is None) is fails
    # counting the tick of the command, the FAILED_AFTER-th tick with the hand still empty
    assert failed == ([(GRASP_TICK + FAILED_AFTER - 1, 1)] if fails else [])
    expected = D * A[1] / np.sum(D * A[1]) if fails else D                # delivered upward, or never ran again
    np.testing.assert_allclose(hand.probs, expected, rtol=0, atol=1e-12)
