"""Goal-set terms beyond the ee position, on the kinematically driven Fetch arm, judged by
MuJoCo's own kinematics: an ee pose (position and orientation) of a random reachable
configuration is reached, and a joint configuration with free joints holds the fixed ones at
their goal; each ends in the controller's goal-reached event."""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from arms import compiled
from models import quaternion
from models.goals import GoalGains, GoalSet
from models.haif.arm import ArmParams
from models.haif.standalone import standalone_arm
from robots.chain import extract_chain


def fetch_arm():
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    qpos = model.jnt_qposadr[[model.joint(n).id for n in chain.names]]
    site = model.site(ee).id

    def ee_at(q):
        data.qpos[qpos] = q
        mujoco.mj_forward(model, data)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, data.site_xmat[site])
        return data.site_xpos[site].copy(), quat
    return chain, ee_at


def drive(controller, goal, steps=300):
    q, velocity = np.zeros(7), np.zeros(7)
    controller.reset({"joint": q})
    controller.write_goal(goal)
    reached = None
    for tick in range(steps):
        velocity = controller.step({"joint": q, "joint_vel": velocity})[2:9]
        if reached is None and any(e.modality == "arm.goal_reached" for e in controller.events):
            reached = tick
        q = q + velocity / 30.0
    return q, reached


def test_an_ee_pose_goal_reaches_position_and_orientation():
    chain, ee_at = fetch_arm()
    position, orientation = ee_at(np.array([0.5, 0.3, 0.2, -0.6, 0.1, 0.7, 0.2]))
    start_angle = quaternion.angle_between(ee_at(np.zeros(7))[1], orientation)
    assert start_angle > 0.5                                         # the orientation has to change
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4))
    q, reached = drive(controller, GoalSet(ee_position=position, ee_orientation=-orientation,   # -q: same rotation
                                           gains=GoalGains(ee=2.0, ee_orientation=2.0)))
    final_position, final_orientation = ee_at(q)
    assert np.linalg.norm(final_position - position) < 0.02
    assert quaternion.angle_between(final_orientation, orientation) < 0.1
    assert reached is not None


def test_a_joint_goal_with_free_joints_holds_the_fixed_ones():
    chain, ee_at = fetch_arm()
    goal = np.array([0.6, np.nan, -0.4, 1.0, np.nan, 0.5, -0.3])
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4))
    q, reached = drive(controller, GoalSet(joints=goal))
    fixed = ~np.isnan(goal)
    assert np.max(np.abs(q[fixed] - goal[fixed])) < 0.05
    assert reached is not None


def test_the_joint_velocity_box_equals_its_numpy_definition_inside_at_and_beyond_the_limits():
    from types import SimpleNamespace

    from models.haif.schedule import joint_velocity_box
    lower = np.array([-1.6, -1.2, -np.inf, -2.2, -np.inf, -2.1, -np.inf])
    upper = np.array([1.6, 1.5, np.inf, 2.2, np.inf, 2.1, np.inf])
    speed, margin, dt = np.array([1.26, 1.0, 1.5, 1.3, 1.5, 2.3, 2.3]), 0.02, 1.0 / 30.0
    box = joint_velocity_box(SimpleNamespace(lower=lower, upper=upper), speed, margin, dt)
    rng = np.random.default_rng(0)
    for _ in range(300):
        angles = rng.uniform(-2.5, 2.5, 7)
        angles[rng.integers(7)] = rng.choice([lower[0] + margin, upper[1] - margin, 3.0])   # at and past a limit
        low, high = box(angles)
        np.testing.assert_array_equal(low, np.maximum(-speed, np.minimum((lower + margin - angles) / dt, 0.0)))
        np.testing.assert_array_equal(high, np.minimum(speed, np.maximum((upper - margin - angles) / dt, 0.0)))
        assert (low <= 0.0).all() and (high >= 0.0).all()
