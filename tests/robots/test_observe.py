"""observe(): the proprioceptive dict of DESIGN.md section 9, against MuJoCo's own state."""
from __future__ import annotations

import mujoco
import numpy as np

from robot_scenes import build
from robots.fetch import ARM_JOINTS


def test_keys_shapes_and_values_against_mujoco():
    model, data, robot = build()
    q = np.array([0.3, -0.4, 1.5 * np.pi + 4 * np.pi, 0.9, -3.5 * np.pi, 1.0, 7.0])   # rolls past +-pi
    robot.set_arm(q)
    robot.set_base_pose(0.7, -0.2, 5.0)
    obs = robot.observe()
    shapes = {"joint": (7,), "joint_vel": (7,), "wheel_pos": (2,), "base_pose": (3,), "ee_pos": (3,),
              "ee_quat": (4,), "is_holding": (1,)}
    assert {key: obs[key].shape for key in shapes} == shapes and obs["held"] is None
    # Wrapped to (-pi, pi], the same angle; limited joints as they are.
    assert np.all((-np.pi < obs["joint"]) & (obs["joint"] <= np.pi))
    np.testing.assert_allclose(np.cos(obs["joint"]), np.cos(q), atol=1e-12)
    np.testing.assert_allclose(np.sin(obs["joint"]), np.sin(q), atol=1e-12)
    np.testing.assert_array_equal(obs["joint"][[0, 1, 3, 5]], q[[0, 1, 3, 5]])
    np.testing.assert_allclose(obs["base_pose"], [0.7, -0.2, 5.0 - 2 * np.pi], atol=1e-12)
    np.testing.assert_allclose(obs["ee_pos"], data.site("ee").xpos, atol=1e-12)
    expected_quat = np.empty(4)
    mujoco.mju_mat2Quat(expected_quat, data.site("ee").xmat)
    assert abs(abs(expected_quat @ obs["ee_quat"]) - 1.0) < 1e-12   # the same rotation (q or -q)
    np.testing.assert_array_equal(obs["joint_vel"], data.qvel[[model.joint(n).dofadr[0] for n in ARM_JOINTS]])


def test_observations_are_copies():
    _, data, robot = build()
    obs = robot.observe()
    for key in ("joint", "joint_vel", "wheel_pos", "base_pose", "ee_pos", "ee_quat"):
        obs[key][:] = 123.0
    fresh = robot.observe()
    assert all(not np.any(fresh[key] == 123.0) for key in ("joint", "joint_vel", "wheel_pos", "base_pose", "ee_pos"))
    assert not np.any(data.qpos == 123.0)
