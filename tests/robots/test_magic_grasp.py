"""Magic grasp: the 0.15 m radius, snapping, release, collisions of what is held, handles."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robot_scenes import add_box, build, rest_ee_position
from robots.action import make_action
from robots.grasp import GraspError
from robots.robot import FetchRobot

EE = rest_ee_position()
HALF = 0.03                                                   # cube half size


def cube_at(offset, name="obj_0"):
    return lambda spec: add_box(spec, name, EE + np.asarray(offset), (HALF, HALF, HALF), free=True)


def lowest_point(data, geom_name):
    geom = data.geom(geom_name)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * HALF
    return float(np.min(geom.xpos[2] + corners @ geom.xmat.reshape(3, 3).T[:, 2]))


@pytest.mark.parametrize("distance, grasped", [(0.14, True), (0.16, False)])
def test_grasp_radius(distance, grasped):
    direction = np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8])
    model, data, robot = build(cube_at(distance * direction), graspable=("obj_0",))
    assert np.linalg.norm(data.body("obj_0").xipos - robot.observe()["ee_pos"]) == pytest.approx(distance, abs=1e-9)
    robot.step(make_action(gripper=1.0))
    obs = robot.observe()
    assert (obs["held"] == "obj_0") is grasped and obs["is_holding"][0] == float(grasped)
    gap = np.linalg.norm(data.body("obj_0").xipos - obs["ee_pos"])
    if grasped:
        assert gap < 5e-3                                     # snapped onto the end-effector point
    else:
        assert gap > 0.15


def test_closest_candidate_wins_and_zero_keeps():
    def scene(spec):
        cube_at([0.0, 0.0, 0.10], "far")(spec)
        cube_at([0.0, 0.0, -0.08], "near")(spec)
    _, _, robot = build(scene, graspable=("far", "near"))
    robot.step(make_action(gripper=0.0))
    assert robot.held is None
    robot.step(make_action(gripper=0.5))
    assert robot.held == "near"
    robot.step(make_action(gripper=0.0))
    assert robot.held == "near"


def test_released_object_falls_and_settles_on_the_floor():
    model, data, robot = build(cube_at([0.0, 0.0, 0.05]), graspable=("obj_0",))
    robot.step(make_action(gripper=1.0))
    for _ in range(15):
        robot.step(make_action())
    assert robot.held == "obj_0"
    height_held = data.body("obj_0").xipos[2]
    robot.step(make_action(gripper=-1.0))
    assert robot.held is None
    heights = []
    for _ in range(60):                                      # 2 s
        robot.step(make_action())
        heights.append(data.body("obj_0").xipos[2])
    assert heights[5] < height_held - 0.05                    # it fell
    assert heights[-1] == pytest.approx(HALF, abs=3e-3)       # resting on a face on the floor
    assert np.linalg.norm(data.joint("obj_0_free").qvel) < 1e-2


def test_held_object_moves_with_the_hand_and_is_stopped_by_a_table():
    table_top = EE[2] - 0.12

    def scene(spec):
        cube_at([0.0, 0.0, 0.0])(spec)
        add_box(spec, "table", (EE[0], EE[1], table_top - 0.02), (0.25, 0.25, 0.02), rgba=(0.5, 0.4, 0.3, 1))

    model, data, robot = build(scene, graspable=("obj_0",))
    robot.step(make_action(gripper=1.0))
    lift = np.zeros(7)
    lift[1] = 0.6                                             # shoulder_lift down: the hand sinks toward the table
    ee_start = robot.observe()["ee_pos"].copy()
    lowest = []
    for step in range(60):
        robot.step(make_action(arm=lift))
        obs = robot.observe()
        lowest.append(lowest_point(data, "obj_0_geom"))
        if step < 4:                                          # free motion: the cube rides with the hand
            assert np.linalg.norm(data.body("obj_0").xipos - obs["ee_pos"]) < 0.01
    assert np.linalg.norm(ee_start - obs["ee_pos"]) > 0.05
    assert obs["held"] == "obj_0"
    assert min(lowest) > table_top - 0.01                     # pressed onto the table, not through it
    assert lowest[-1] < table_top + 0.01                      # and it did reach the table


def drawer_scene(spec):
    """A drawer that opens toward -x (toward the robot), its handle at the hand's rest position."""
    cabinet = spec.worldbody.add_body(name="cabinet", pos=list(EE + np.array([0.02, 0, 0])))
    drawer = cabinet.add_body(name="drawer", pos=[0, 0, 0])
    drawer.add_joint(name="drawer_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[-1, 0, 0], range=[0, 0.5], damping=5.0)
    drawer.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.2, 0.2, 0.06], pos=[0.2, 0, 0], mass=2.0)
    drawer.add_site(name="handle_drawer", pos=[-0.02, 0, 0], size=[0.01, 0, 0])


@pytest.mark.parametrize("grasp", [True, False])
def test_grasped_handle_drags_the_drawer_open(grasp):
    model, data, robot = build(drawer_scene, handles=("handle_drawer",))
    robot.step(make_action(gripper=1.0 if grasp else 0.0))
    assert robot.held == ("drawer" if grasp else None)
    for _ in range(60):                                      # 2 s backwards at 0.3 m/s
        robot.step(make_action(-0.3, 0.0))
    opening = data.joint("drawer_slide").qpos[0]
    if grasp:
        assert opening >= 0.4                                 # the benchmark's "drawer open"
        assert robot.held == "drawer"
    else:
        assert opening == pytest.approx(0.0, abs=1e-3)


def test_unusable_graspables_are_named_errors():
    model, data, _ = build(lambda spec: add_box(spec, "fixed_box", (2, 2, 0.1), (0.1, 0.1, 0.1)))
    with pytest.raises(GraspError, match="'fixed_box'.*free joint"):
        FetchRobot(model, data, graspable=("fixed_box",))
    with pytest.raises(GraspError, match="'missing'"):
        FetchRobot(model, data, graspable=("missing",))
    with pytest.raises(GraspError, match="'handle_nothing'"):
        FetchRobot(model, data, handles=("handle_nothing",))
