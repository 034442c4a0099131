"""The arm's g_e chain against MuJoCo's own kinematics, the DH form against the DH matrix, and
every kinematic Jacobian against the shared finite-difference harness."""
from __future__ import annotations

import sys
from pathlib import Path

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "fg_engine"))
from jacobian_harness import check_factor, check_function  # noqa: E402

from arms import ARMS, compiled  # noqa: E402
from fg_engine import Gaussian, Graph  # noqa: E402
from fg_engine.compiled import python_entry  # noqa: E402
from models import quaternion as quat  # noqa: E402
from models.haif.arm import build_arm  # noqa: E402
from models.haif.beliefs import PoseBelief, PoseFactor  # noqa: E402
from models.haif.kinematic_functions import DHJoint, FixedOffset, OffsetJoint  # noqa: E402
from models.haif.obstacle_force import SegmentRepulsor  # noqa: E402
from models.obstacles import SphereObstacles  # noqa: E402
from robots.chain import extract_chain  # noqa: E402


def same_rotation(p, q, atol):
    """q and -q are the same rotation: compare up to sign, componentwise."""
    return min(np.abs(p - q).max(), np.abs(p + q).max()) < atol


def random_pose(rng):
    return np.concatenate([rng.normal(size=3), quat.normalize(rng.normal(size=4))])


@pytest.mark.parametrize("name", sorted(ARMS))
def test_g_e_chain_reproduces_mujoco(name):
    """Composing g_e from the clamped root reproduces MuJoCo's joint anchors, body orientations
    and end-effector pose at random configurations (1e-9)."""
    model, data, ee, root = compiled(name)
    chain = extract_chain(model, ee, root=root, data=data)
    graph = Graph()
    graph.add_level("haif")
    arm = build_arm(graph, chain, "haif")
    joints = [model.joint(n).id for n in chain.names]
    bodies = [int(model.jnt_bodyid[j]) for j in joints]
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee)
    rng = np.random.default_rng(7)
    lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    root_id = 0 if root is None else model.body(root).id
    for _ in range(10):
        q = rng.uniform(lower, upper)
        data.qpos[model.jnt_qposadr[joints]] = q
        mujoco.mj_forward(model, data)
        root_pose = np.concatenate([data.xpos[root_id], data.xquat[root_id]])
        poses = arm.predicted_poses(q, root_pose)
        np.testing.assert_allclose([p[:3] for p in poses[:-1]], data.xanchor[joints], atol=1e-9)
        for j, body in enumerate(bodies):
            if j + 1 == len(bodies) or bodies[j + 1] != body:       # the body frame after its last hinge
                assert same_rotation(poses[j][3:], data.xquat[body], 1e-9)
        if site >= 0:
            ee_pos, ee_mat = data.site_xpos[site], data.site_xmat[site]
        else:
            body = model.body(ee).id
            ee_pos, ee_mat = data.xpos[body], data.xmat[body]
        ee_quat = np.empty(4)
        mujoco.mju_mat2Quat(ee_quat, ee_mat)
        np.testing.assert_allclose(poses[-1][:3], ee_pos, atol=1e-9)
        assert same_rotation(poses[-1][3:], ee_quat, 1e-9)


@pytest.mark.parametrize("name", sorted(ARMS))
def test_controller_g_e_events_pose_and_fused_kernel_use_the_one_forward_kinematics(name):
    """models.kinematics.forward_kinematics (compared with MuJoCo in tests/robots) is the home: the
    controller's g_e chain, the events' one-call ee pose and the fused plan's pose kernel
    (models.haif.compiled_kernels._pose_factor, its predicted pose is -eps for a zero output belief)
    give its link and ee poses."""
    from models.haif.compiled_kernels import _pose_factor
    from models.haif.fast_kinematics import EEPose
    pose_factor = python_entry(_pose_factor)
    from models.kinematics import forward_kinematics
    model, data, ee, root = compiled(name)
    chain = extract_chain(model, ee, root=root, data=data)
    graph = Graph()
    graph.add_level("haif")
    arm, fast = build_arm(graph, chain, "haif"), EEPose(chain)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, root_pose = rng.uniform(-2.5, 2.5, chain.n_joints), random_pose(rng)
        positions, orientations = forward_kinematics(chain, q, root_pose[:3], root_pose[3:])
        home = np.concatenate([positions, orientations], axis=1)                    # (n + 1, 7)
        np.testing.assert_allclose(arm.predicted_poses(q, root_pose), home, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast(q, root_pose), home[-1], rtol=0, atol=1e-12)
        prev = root_pose
        for j in range(chain.n_joints + 1):
            joint = j < chain.n_joints
            offset = (chain.offset_pos[j], chain.offset_quat[j], chain.axis[j]) if joint else \
                (chain.ee_pos, chain.ee_quat, np.zeros(3))
            X = np.concatenate([prev, np.zeros(7), [q[j] if joint else 0.0]])
            par = np.concatenate([*offset, np.ones(7)])
            eps = np.empty(7)
            pose_factor(np.zeros((15, 15)), np.zeros(15), X, 7, 0, 14 if joint else -1, 7, 0, 14 if joint else -1,
                         par, np.empty((7, 15)), np.empty(15, np.int64), eps)
            np.testing.assert_allclose(-eps, home[j], rtol=0, atol=1e-12)
            prev = home[j]


def dh_matrix(theta, length, offset, twist):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(twist), np.sin(twist)
    return np.array([[ct, -st * ca, st * sa, length * ct], [st, ct * ca, -ct * sa, length * st],
                     [0, sa, ca, offset], [0, 0, 0, 1.0]])


def test_dh_joint_equals_dh_matrix_product():
    """q_j = q_z(theta) q_x(alpha) = [c_t c_a, c_t s_a, s_t s_a, s_t c_a] (the corrected appendix formula)."""
    rng = np.random.default_rng(1)
    params = rng.uniform(-1, 1, size=(5, 3))
    thetas = rng.uniform(-np.pi, np.pi, size=5)
    pose = np.array([0.1, -0.2, 0.3, *quat.normalize(rng.normal(size=4))])
    world = np.eye(4)
    world[:3, :3], world[:3, 3] = quat.to_matrix(pose[3:]), pose[:3]
    for (length, offset, twist), theta in zip(params, thetas):
        pose = DHJoint(length, offset, twist)(np.array([theta]), pose)
        world = world @ dh_matrix(theta, length, offset, twist)
        np.testing.assert_allclose(pose[:3], world[:3, 3], atol=1e-12)
        np.testing.assert_allclose(quat.to_matrix(pose[3:]), world[:3, :3], atol=1e-12)


def test_kinematic_jacobians_against_finite_differences():
    rng = np.random.default_rng(2)
    prev = random_pose(rng) * np.array([1, 1, 1, 1.1, 0.9, 1.2, 1.0])     # off the unit sphere too
    check_function(OffsetJoint(rng.normal(size=3), quat.normalize(rng.normal(size=4)), np.array([0.6, 0.0, 0.8])),
                   [np.array([0.7]), prev])
    check_function(DHJoint(0.3, 0.1, -0.7), [np.array([-1.2]), prev])
    check_function(FixedOffset(rng.normal(size=3), quat.normalize(rng.normal(size=4))), [prev])


def test_pose_factor_and_segment_repulsor_gradients():
    rng = np.random.default_rng(3)
    link, prev = PoseBelief("link"), PoseBelief("prev")
    theta = Gaussian("theta", dim=1, order=2, mean=np.array([[0.4], [0.1]]))
    prev.mean[0] = random_pose(rng)
    g = OffsetJoint(np.array([0.1, 0.2, -0.1]), quat.normalize(rng.normal(size=4)), np.array([0.0, 0.6, 0.8]))
    link.mean[0] = g(theta.mean[0], prev.mean[0]) + 0.05 * rng.normal(size=7)
    check_factor(PoseFactor("g_e", link, (theta, prev), g, np.array([3.0] * 3 + [5.0] * 4)))
    link.mean[0, 3:] *= -1.0                                          # opposite hemisphere: same rotation
    check_factor(PoseFactor("g_e", link, (theta, prev), g, 2.0))
    spheres = SphereObstacles(np.array([[0.5, 0.0, 0.1]]), np.array([0.05]))
    force = SegmentRepulsor(spheres, gain=0.01, gamma=0.2)
    own, other = np.r_[0.3, 0.0, 0.0, 1, 0, 0, 0], np.r_[0.7, 0.05, 0.0, 1, 0, 0, 0]
    force.refresh(own, other)
    assert force.point is not None
    check_function(force, [own, other], atol=1e-5)
    stiffness = np.linalg.eigvalsh(force.jacobians(own, other)[0][:3, :3])
    assert stiffness.max() <= 1e-12 and np.count_nonzero(np.abs(stiffness) > 1e-9) == 1   # along the normal only
    away = force(own, other)[:3]
    assert away[2] < 0                                                # pushes the segment away (down: the sphere is above)


def test_pose_accumulation_equals_the_dense_gauss_newton_product():
    """_accumulate_pose (the pose kernel's J^T Pi J and J^T Pi eps over its columns' rows) against
    numpy's dense products, for Jacobians with the pose factor's sparsity (POSE_LO:POSE_HI), with
    and without columns that are not updated (slot -1)."""
    from models.haif.compiled_kernels import POSE_HI, POSE_LO, _accumulate_pose
    accumulate = python_entry(_accumulate_pose)
    rng = np.random.default_rng(5)
    for trial in range(20):
        J = rng.normal(size=(7, 15))
        for column, (lo, hi) in enumerate(zip(POSE_LO, POSE_HI)):
            J[:lo, column], J[hi:, column] = 0.0, 0.0
        pi, eps = rng.uniform(0.1, 3.0, 7), rng.normal(size=7)
        slots = rng.permutation(20)[:15]
        if trial % 2:
            slots[rng.random(15) < 0.3] = -1
        H, g = np.zeros((20, 20)), np.zeros(20)
        accumulate(H, g, J, slots, pi, eps)
        kept = slots >= 0
        expected_H, expected_g = np.zeros((20, 20)), np.zeros(20)
        expected_H[np.ix_(slots[kept], slots[kept])] = (J.T @ np.diag(pi) @ J)[np.ix_(kept, kept)]
        expected_g[slots[kept]] = (J.T @ (pi * eps))[kept]
        np.testing.assert_allclose(H, expected_H, rtol=0, atol=1e-12)
        np.testing.assert_allclose(g, expected_g, rtol=0, atol=1e-12)
