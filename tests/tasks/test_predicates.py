"""Each success predicate on its own: thresholds of HAB_REFERENCE.md, both sides of every boundary,
and the predicates read in a running scene against MuJoCo's own state."""
import numpy as np
import pytest

from tasks import predicates
from tasks.furniture.parts import Articulation
from tasks.world import SimWorld

DRAWER = Articulation(body="drawer_0", joint="drawer_0_slide", kind="drawer", open_at=0.4, closed_at=0.1, upper=0.5)
DOOR = Articulation(body="fridge_door", joint="fridge_door_hinge", kind="door", open_at=1.42, closed_at=0.15, upper=2.36)


def test_picked_needs_the_correct_object():
    assert predicates.picked("obj_3", "obj_3")
    assert not predicates.picked("obj_4", "obj_3")
    assert not predicates.picked(None, "obj_3")
    assert not predicates.picked("drawer_0", "obj_3")


@pytest.mark.parametrize("offset, expected", [(0.0, True), (0.149, True), (0.151, False), (0.3, False)])
def test_placed_within_015_m_of_the_goal(offset, expected):
    goal = np.array([1.0, 2.0, 0.8])
    direction = np.array([2.0, -1.0, 0.5]) / np.linalg.norm([2.0, -1.0, 0.5])
    assert predicates.placed(goal + offset * direction, goal, None, "obj_0") is expected


def test_placed_is_false_while_the_object_is_held():
    goal = np.array([1.0, 2.0, 0.8])
    assert not predicates.placed(goal, goal, "obj_0", "obj_0")
    assert predicates.placed(goal, goal, "obj_1", "obj_0")          # holding another object is fine


@pytest.mark.parametrize("art, q, is_open, is_closed", [
    (DRAWER, 0.0, False, True), (DRAWER, 0.1, False, True), (DRAWER, 0.11, False, False),
    (DRAWER, 0.39, False, False), (DRAWER, 0.4, True, False), (DRAWER, 0.5, True, False),
    (DOOR, 0.0, False, True), (DOOR, 0.15, False, True), (DOOR, 0.16, False, False),
    (DOOR, 1.41, False, False), (DOOR, 1.42, True, False), (DOOR, 2.356, True, False),
])
def test_open_and_closed_thresholds(art, q, is_open, is_closed):
    assert predicates.is_open(q, art) is is_open
    assert predicates.is_closed(q, art) is is_closed


@pytest.mark.parametrize("macro, micro", [(0, 0), (4, 20)])
def test_scene_articulations_carry_the_benchmark_thresholds(macro, micro):
    from tasks.apartment.build import build_apartment
    from tasks.apartment.catalog import layout
    arts = build_apartment(layout(macro, micro)).articulations
    drawers = [a for a in arts if a.kind == "drawer"]
    doors = [a for a in arts if a.kind == "door"]
    assert len(drawers) >= 3 and len(doors) == 1
    assert all((a.open_at, a.closed_at, a.upper) == (0.4, 0.1, 0.5) for a in drawers)
    assert (doors[0].open_at, doors[0].closed_at) == (1.42, 0.15) and abs(doors[0].upper - 2.36) < 1e-9


@pytest.mark.parametrize("base, target, expected", [
    ((0.0, 0.0, 0.0), (0.79, 0.0, 0.29), True), ((0.0, 0.0, 0.0), (0.81, 0.0, 0.0), False),
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.31), False), ((1.0, 1.0, 3.1), (1.5, 1.2, -3.1), True),
    ((1.0, 1.0, np.pi), (1.0, 1.0, -np.pi + 0.2), True), ((1.0, 1.0, 0.0), (1.0, 1.0, 2 * np.pi), True),
])
def test_robot_at_wraps_the_heading(base, target, expected):
    assert predicates.robot_at(np.array(base), np.array(target)) is expected


def test_sim_world_handle_at_matches_mujoco_kinematics():
    """handle_at(body, q) (closed-form) against MuJoCo's forward kinematics with the joint set to q."""
    import mujoco
    from tasks.env import SetTableEnv

    env = SetTableEnv(split="val", index=2)
    env.reset(seed=1)
    model, data = env.model, env.data
    scratch = mujoco.MjData(model)
    drawer = env.episode.stages[0].articulation
    for art in (drawer, env.episode.stages[4].articulation):
        for q in (0.0, 0.2, art.upper * 0.9):
            predicted = env.world.handle_at(art.body, q)
            scratch.qpos[:] = data.qpos
            scratch.qpos[model.joint(art.joint).qposadr[0]] = q
            mujoco.mj_kinematics(model, scratch)
            np.testing.assert_allclose(predicted, scratch.site_xpos[model.site(art.handle).id], atol=1e-9)
    world = SimWorld(model, data, lambda: None)
    assert world.joint(drawer.joint) == data.qpos[model.joint(drawer.joint).qposadr[0]]
    np.testing.assert_array_equal(world.position("obj_0"), data.xipos[model.body("obj_0").id])
    env.close()
