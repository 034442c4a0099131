"""extract_chain + models.kinematics.forward_kinematics against MuJoCo's own kinematics."""
from __future__ import annotations

import robots  # noqa: F401
import mujoco
import numpy as np
import pytest

from models import quaternion as quat
from models.kinematics import ChainError, forward_kinematics
from robot_scenes import build
from robots.chain import extract_chain
from robots.fetch import ARM_JOINTS, ARM_LINKS


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def random_quat(rng):
    return unit(rng.normal(size=4))


def skewed_arm_spec(rng) -> mujoco.MjSpec:
    """A 5-hinge arm on a rotated pedestal: body quats, joint anchors, oblique axes, and two
    hinges in one body; the tip is a rotated, offset site. Root body: `pedestal`."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    pedestal = spec.worldbody.add_body(name="pedestal", pos=[0.3, -0.2, 0.5], quat=random_quat(rng))
    pedestal.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0])
    parent = pedestal
    layout = [1, 2, 1, 1]                                     # hinges per body
    for b, count in enumerate(layout):
        body = parent.add_body(name=f"link{b}", pos=rng.uniform(-0.3, 0.3, 3), quat=random_quat(rng))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.1, 0.05, 0], size=[0.02, 0, 0])
        for k in range(count):
            body.add_joint(name=f"j{b}_{k}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=unit(rng.normal(size=3)),
                           pos=rng.uniform(-0.05, 0.05, 3), range=[-2.0, 2.0])
        parent = body
    parent.add_site(name="tip", pos=[0.12, -0.03, 0.07], quat=random_quat(rng))
    return spec


def planar_offset_arm_spec() -> mujoco.MjSpec:
    """A 3-hinge arm hanging off a world-fixed shelf, tip is a body (not a site); root: world."""
    spec = mujoco.MjSpec()
    shelf = spec.worldbody.add_body(name="shelf", pos=[0, 0, 1.0], quat=[np.cos(0.3), 0, np.sin(0.3), 0])
    upper = shelf.add_body(name="upper", pos=[0.1, 0.02, -0.05])
    upper.add_joint(name="shoulder", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    upper.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.4, 0, 0], size=[0.03, 0, 0])
    fore = upper.add_body(name="fore", pos=[0.4, 0, 0.01], quat=unit([1, 0.2, 0, 0.1]))
    fore.add_joint(name="elbow", type=mujoco.mjtJoint.mjJNT_HINGE, axis=unit([0.2, 1, 0]), pos=[0.0, 0.0, 0.02])
    fore.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0.3, 0, 0], size=[0.025, 0, 0])
    hand = fore.add_body(name="hand", pos=[0.3, -0.01, 0])
    hand.add_joint(name="wrist", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0])
    hand.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.01])
    return spec


def check_against_mujoco(model, data, chain, tip_site=None, tip_body=None, samples=20, rng=None):
    """forward_kinematics(chain) == MuJoCo's xanchor / xquat / xpos / site pose for random angles."""
    joints = [model.joint(name).id for name in chain.names]
    bodies = [int(model.jnt_bodyid[j]) for j in joints]
    for _ in range(samples):
        lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
        upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
        q = rng.uniform(lower, upper)
        data.qpos[model.jnt_qposadr[joints]] = q
        mujoco.mj_forward(model, data)
        positions, orientations = forward_kinematics(chain, q)
        np.testing.assert_allclose(positions[:-1], data.xanchor[joints], atol=1e-9)
        for j, body in zip(range(len(joints)), bodies):
            last_in_body = j + 1 == len(joints) or bodies[j + 1] != body
            if last_in_body:                                    # the link frame is the body frame, moved by its anchor
                assert quat.angle_between(orientations[j], data.xquat[body]) < 1e-7
                body_origin = positions[j] + quat.rotate(orientations[j], -model.jnt_pos[joints[j]])
                np.testing.assert_allclose(body_origin, data.xpos[body], atol=1e-9)
        if tip_site is not None:
            np.testing.assert_allclose(positions[-1], data.site_xpos[tip_site], atol=1e-9)
            site_quat = np.zeros(4)
            mujoco.mju_mat2Quat(site_quat, data.site_xmat[tip_site])
            assert quat.angle_between(orientations[-1], site_quat) < 1e-7
        if tip_body is not None:
            np.testing.assert_allclose(positions[-1], data.xpos[tip_body], atol=1e-9)


def test_fetch_arm_chain_reproduces_mujoco_for_random_configurations():
    model, data, robot = build()
    robot.set_base_pose(1.2, -0.7, 2.1)
    chain = robot.arm_chain()
    assert chain.names == ARM_JOINTS
    np.testing.assert_allclose(chain.max_velocity, [1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268])
    np.testing.assert_allclose(chain.root_pos, data.body("torso_lift_link").xpos)
    check_against_mujoco(model, data, chain, tip_site=model.site("ee").id, rng=np.random.default_rng(1))
    links = [model.body(name).id for name in ARM_LINKS]
    np.testing.assert_allclose(forward_kinematics(chain, data.qpos[[model.joint(n).qposadr[0] for n in ARM_JOINTS]])[0][:-1],
                               data.xpos[links], atol=1e-9)     # Fetch joints sit at their body origins


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_skewed_arm_with_anchors_and_two_hinges_per_body(seed):
    rng = np.random.default_rng(seed)
    model = skewed_arm_spec(rng).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chain = extract_chain(model, "tip", root="pedestal", data=data)
    assert chain.names == ("j0_0", "j1_0", "j1_1", "j2_0", "j3_0")
    np.testing.assert_allclose(chain.lower, -2.0)
    check_against_mujoco(model, data, chain, tip_site=model.site("tip").id, rng=rng)


def test_arm_rooted_at_the_world_with_a_body_tip():
    model = planar_offset_arm_spec().compile()
    data = mujoco.MjData(model)
    chain = extract_chain(model, "hand")
    assert chain.names == ("shoulder", "elbow", "wrist")
    assert np.all(np.isinf(chain.lower)) and np.all(np.isinf(chain.max_velocity))
    check_against_mujoco(model, data, chain, tip_body=model.body("hand").id, rng=np.random.default_rng(5))


@pytest.mark.parametrize("kind, label", [(mujoco.mjtJoint.mjJNT_SLIDE, "slide"), (mujoco.mjtJoint.mjJNT_BALL, "ball")])
def test_non_hinge_joint_on_the_path_is_an_error_naming_it(kind, label):
    spec = planar_offset_arm_spec()
    spec.joint("elbow").type = kind
    model = spec.compile()
    with pytest.raises(ChainError, match=rf"'elbow'.*{label}"):
        extract_chain(model, "hand")


def test_free_joint_on_the_path_is_an_error_naming_it():
    spec = planar_offset_arm_spec()
    shelf = spec.body("shelf")
    shelf.add_freejoint(name="shelf_free")                    # free joints live on top-level bodies
    shelf.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.02])
    model = spec.compile()
    with pytest.raises(ChainError, match=r"'shelf_free'.*free"):
        extract_chain(model, "hand")
    assert extract_chain(model, "hand", root="shelf").names == ("shoulder", "elbow", "wrist")


def test_bad_names_are_errors():
    model = planar_offset_arm_spec().compile()
    with pytest.raises(ChainError, match="'nope'"):
        extract_chain(model, "nope")
    with pytest.raises(ChainError, match="'hand'"):
        extract_chain(model, "shelf", root="hand")               # root below the tip
    with pytest.raises(ChainError, match="no hinge"):
        extract_chain(model, "shelf")


def test_joints_above_the_root_do_not_matter():
    """The Fetch base has slide joints above torso_lift_link; rooted there, they are not on the path."""
    model, _, _ = build()
    with pytest.raises(ChainError, match="base_x_joint.*slide"):
        extract_chain(model, "ee")
