"""The goal-set link from a categorical of the level above: the controller's goal-set target and
the attractors it drives hold mu* = q @ table (1e-12), the heading the circular mean
atan2(q @ sin, q @ cos) (a table across +-pi), free joints stay free, the gripper is q @ commands."""
from __future__ import annotations

import numpy as np
import pytest

from arms import compiled
from fg_engine import Categorical, Graph
from models.goals import GoalGains, GoalSet
from models.haif.links import link_goal_set
from models.haif.whole_body import BaseGeometry, declare_whole_body
from robots.chain import extract_chain


def test_goal_set_table_link_writes_the_posterior_average():
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    graph = Graph("g")
    graph.add_level("skill")
    approach = graph.add_variable(Categorical("approach", states=("a", "b", "c"), level="skill"))
    handles = declare_whole_body(graph, "whole_body", "wb", chain, BaseGeometry(0.06, 0.37), parent="skill")
    rng = np.random.default_rng(3)
    ee_goals, bases = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    headings = np.array([np.pi - 0.2, -np.pi + 0.3, 2.9])
    joints = rng.normal(size=(3, 7))
    joints[:, 4] = np.nan                                              # joint 4 free in every row
    table = [GoalSet(ee_position=ee_goals[k], base_position=bases[k], base_heading=headings[k], joints=joints[k],
                     gripper=[1.0, -1.0, 0.0][k], gains=GoalGains(ee=1.0 + k, base=2.0, heading=0.5, joints=1.5))
             for k in range(3)]
    link = link_goal_set(graph, approach, handles, table)
    q = np.array([0.2, 0.5, 0.3])
    approach.set_probs(q)
    revision = handles.goal.revision
    link.propagate(graph)
    assert handles.goal.revision == revision + 1                       # a new goal: events re-armed
    goal = handles.goal.goal
    np.testing.assert_allclose(goal.ee_position, q @ ee_goals, rtol=0, atol=1e-12)
    np.testing.assert_allclose(goal.base_position, q @ bases, rtol=0, atol=1e-12)
    circular = np.arctan2(q @ np.sin(headings), q @ np.cos(headings))
    assert abs(goal.base_heading - circular) < 1e-12
    assert abs(circular) > 2.5                                          # (a linear mean would give ~0.3)
    # ... and the forces the target drives
    ee = handles.arm.ee_goal
    np.testing.assert_allclose(ee.setpoint[:3], q @ ee_goals, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ee.gain * ee.weights[:3], q @ np.array([1.0, 2.0, 3.0]), rtol=0, atol=1e-12)
    assert np.all(ee.weights[3:] == 0.0)                                # no orientation goal
    base = graph.factors["wb.base_dynamics"].forces[0][0]
    np.testing.assert_allclose(base.setpoint, [*(q @ bases), circular], rtol=0, atol=1e-12)
    np.testing.assert_allclose(base.gain * base.mask, [2.0, 2.0, 0.5], rtol=0, atol=1e-12)
    fixed = [j for j in range(7) if j != 4]
    np.testing.assert_allclose([handles.arm.joint_goals[j].setpoint[0] for j in fixed], (q @ joints)[fixed],
                               rtol=0, atol=1e-12)
    assert handles.arm.joint_goals[4].gain == 0.0
    assert abs(goal.gripper - q @ np.array([1.0, -1.0, 0.0])) < 1e-12
    # the averaged command (-0.3) is below the deadband: the robot keeps what it holds
    assert handles.gripper.value[0] == 0.0
    link.propagate(graph)                                               # the same q again: not a new goal
    assert handles.goal.revision == revision + 1


def test_gripper_command_passes_the_deadband_only_with_most_of_the_belief():
    from models.goals import average_goal_sets
    from models.haif.goal_target import GRIPPER_DEADBAND

    table = [GoalSet(gripper=1.0), GoalSet(gripper=-1.0), GoalSet()]
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    handles = declare_whole_body(Graph("g"), "whole_body", "wb", chain, BaseGeometry(0.06, 0.37))
    for q, expected in (([0.1, 0.8, 0.1], -0.7), ([0.6, 0.0, 0.4], 0.6), ([0.3, 0.0, 0.7], 0.0)):
        handles.goal.write(average_goal_sets(table, q))
        assert abs(expected) >= GRIPPER_DEADBAND or expected == 0.0
        assert handles.gripper.value[0] == pytest.approx(expected, abs=1e-12)
