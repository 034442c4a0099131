"""The MJCF's kinematics against an FK written here from the URDF joint table (independent oracle)."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robot_scenes import build
from robots.fetch import ARM_JOINTS, ARM_LINKS, fetch_spec
from robots.fetch_urdf import ARM_TABLE, EE_OFFSET, GRIPPER_ORIGIN, TORSO_HEIGHT, TORSO_ORIGIN

# The URDF table, typed in again from the Fetch URDF (xyz origins, axes, limits) rather than imported.
URDF_ARM = [
    ((0.119525, 0.0, 0.34858), (0, 0, 1), (-1.6056, 1.6056)),
    ((0.117, 0.0, 0.06), (0, 1, 0), (-1.221, 1.518)),
    ((0.219, 0.0, 0.0), (1, 0, 0), None),
    ((0.133, 0.0, 0.0), (0, 1, 0), (-2.251, 2.251)),
    ((0.197, 0.0, 0.0), (1, 0, 0), None),
    ((0.1245, 0.0, 0.0), (0, 1, 0), (-2.16, 2.16)),
    ((0.1385, 0.0, 0.0), (1, 0, 0), None),
]
URDF_MAX_VELOCITY = [1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268]


def rotation(axis, angle):
    """Rodrigues' formula."""
    axis = np.asarray(axis, float)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def urdf_fk(base_pose, q):
    """World positions of the 7 arm links, gripper_link and the ee point; 4x4 homogeneous chain."""
    x, y, yaw = base_pose
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation((0, 0, 1), yaw), (x, y, 0.0)

    def child(T, xyz, R=np.eye(3)):
        local = np.eye(4)
        local[:3, :3], local[:3, 3] = R, xyz
        return T @ local

    T = child(T, (-0.086875, 0.0, 0.37743 + 0.15))            # torso_lift_link at 0.15 m lift
    positions = []
    for (xyz, axis, _), angle in zip(URDF_ARM, q):
        T = child(T, xyz, rotation(axis, angle))
        positions.append(T[:3, 3].copy())
    T = child(T, (0.16645, 0.0, 0.0))                         # gripper_link
    positions.append(T[:3, 3].copy())
    positions.append((T @ np.array([0.08, 0.0, 0.0, 1.0]))[:3])   # habitat's ee point
    return np.array(positions), T[:3, :3]


def random_configuration(rng):
    q = np.empty(7)
    for j, (_, _, limits) in enumerate(URDF_ARM):
        q[j] = rng.uniform(*limits) if limits else rng.uniform(-np.pi, np.pi)
    return q


def test_mjcf_link_positions_match_urdf_fk():
    model, data, robot = build()
    rng = np.random.default_rng(0)
    links = [model.body(name).id for name in (*ARM_LINKS, "gripper_link")]
    for _ in range(25):
        base = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-np.pi, np.pi))
        q = random_configuration(rng)
        robot.set_base_pose(*base)
        robot.set_arm(q)
        expected, gripper_rotation = urdf_fk(base, q)
        np.testing.assert_allclose(data.xpos[links], expected[:-1], atol=1e-6)
        np.testing.assert_allclose(robot.observe()["ee_pos"], expected[-1], atol=1e-6)
        np.testing.assert_allclose(data.xmat[links[-1]].reshape(3, 3), gripper_rotation, atol=1e-6)


def test_joint_limits_and_velocity_limits_follow_the_urdf():
    model = fetch_spec().compile()
    for (_, axis, limits), name, vmax in zip(URDF_ARM, ARM_JOINTS, URDF_MAX_VELOCITY):
        joint = model.joint(name)
        np.testing.assert_allclose(model.jnt_axis[joint.id], axis)
        assert bool(model.jnt_limited[joint.id]) == (limits is not None)
        if limits:
            np.testing.assert_allclose(model.jnt_range[joint.id], limits)
        np.testing.assert_allclose(model.actuator(f"{name}_vel").ctrlrange, [-vmax, vmax])
    # The module's table carries the same numbers.
    assert [row.origin for row in ARM_TABLE] == [xyz for xyz, _, _ in URDF_ARM]
    assert GRIPPER_ORIGIN == (0.16645, 0.0, 0.0) and EE_OFFSET == (0.08, 0.0, 0.0)
    assert TORSO_HEIGHT == 0.15 and TORSO_ORIGIN == (-0.086875, 0.0, 0.37743)


def test_head_camera_sits_where_habitat_puts_it():
    model, data, _ = build()
    # HAB_REFERENCE: about (0.164, 0, 1.211) from base_link with the torso at 0.15 m.
    np.testing.assert_allclose(data.cam("head_camera").xpos, [0.164, 0.0, 1.211], atol=0.01)
    assert model.cam_fovy[model.camera("head_camera").id] == pytest.approx(90.0)


def test_cli_writes_a_standalone_mjcf_with_the_same_kinematics(tmp_path):
    from tasks.cli import main

    out = tmp_path / "fetch.xml"
    assert main(["robot", "fetch", "--out", str(out)]) == 0
    loaded = mujoco.MjModel.from_xml_path(str(out))
    built = fetch_spec().compile()
    assert loaded.nq == built.nq and loaded.nu == built.nu
    np.testing.assert_allclose(loaded.jnt_range, built.jnt_range, atol=1e-9)
    np.testing.assert_allclose(loaded.body_pos, built.body_pos, atol=1e-9)
    data = mujoco.MjData(loaded)
    q = random_configuration(np.random.default_rng(3))
    data.qpos[[loaded.joint(n).qposadr[0] for n in ARM_JOINTS]] = q
    mujoco.mj_forward(loaded, data)
    expected, _ = urdf_fk((0.0, 0.0, 0.0), q)
    np.testing.assert_allclose(data.site("ee").xpos, expected[-1], atol=1e-6)
