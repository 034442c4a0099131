"""Determinism: the same seed and actions give the same trajectory, bit for bit."""
from __future__ import annotations

import mujoco
import numpy as np

from robot_scenes import add_box, build, rest_ee_position
from robots.action import ACTION_HIGH, ACTION_LOW
from robots.fetch import ARM_REST
from robots.robot import FetchRobot

EE = rest_ee_position()
STEPS = 90


def scene(spec):
    add_box(spec, "obj_0", EE + [0.0, 0.0, 0.06], (0.03, 0.03, 0.03), free=True)
    add_box(spec, "wall", (1.2, 0.0, 0.5), (0.05, 2.0, 0.5))


def actions(seed):
    """Random actions over the whole box (past the bounds too: clipping is part of the run), with
    the gripper grasping for the first third, keeping, then releasing."""
    rng = np.random.default_rng(seed)
    low, high = 1.5 * ACTION_LOW, 1.5 * ACTION_HIGH
    sequence = rng.uniform(low, high, size=(STEPS, 10))
    sequence[:, 9] = np.repeat([1.0, 0.0, -1.0], STEPS // 3)
    return sequence, rng.uniform(-0.04, 0.04, size=3)        # start pose near the origin: obj_0 within reach


def trajectory(seed, model=None):
    """(qpos, qvel, ee_pos, held flags) per step for the seed's start pose and actions."""
    if model is None:
        model, data, robot = build(scene, graspable=("obj_0",))
    else:
        data = mujoco.MjData(model)
        robot = FetchRobot(model, data, graspable=("obj_0",))
        robot.set_arm(ARM_REST)                               # as build() does
    sequence, start = actions(seed)
    robot.set_base_pose(*start)
    qpos, qvel, ee, held = [], [], [], []
    for action in sequence:
        robot.step(action)
        obs = robot.observe()
        qpos.append(data.qpos.copy())
        qvel.append(data.qvel.copy())
        ee.append(obs["ee_pos"])
        held.append(obs["held"])
    return model, np.array(qpos), np.array(qvel), np.array(ee), held


def test_same_seed_same_trajectory_different_seed_different():
    model, *first = trajectory(7)
    _, *second = trajectory(7)
    _, *reused = trajectory(7, model=model)                   # same model (its grasp weld was retargeted), new data
    assert "obj_0" in first[3]                                # the run did grasp something
    for a, b, c in zip(first[:3], second[:3], reused[:3]):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    assert first[3] == second[3] == reused[3]
    _, *other = trajectory(8)
    assert np.abs(other[0] - first[0]).max() > 0.1


def test_same_state_same_images():
    frames = []
    for _ in range(2):
        _, _, robot = build(scene, graspable=("obj_0",))
        sequence, start = actions(3)
        robot.set_base_pose(*start)
        for action in sequence[:20]:
            robot.step(action)
        frames.append(robot.rgbd("head_camera") + robot.rgbd("arm_camera"))
        robot.close()
    for first, second in zip(*frames):
        np.testing.assert_array_equal(first, second)
