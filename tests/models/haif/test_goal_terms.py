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

    from models.haif.velocity_box import JointVelocityBox
    lower = np.array([-1.6, -1.2, -np.inf, -2.2, -np.inf, -2.1, -np.inf])
    upper = np.array([1.6, 1.5, np.inf, 2.2, np.inf, 2.1, np.inf])
    speed, margin, dt = np.array([1.26, 1.0, 1.5, 1.3, 1.5, 2.3, 2.3]), 0.02, 1.0 / 30.0
    box = JointVelocityBox(SimpleNamespace(lower=lower, upper=upper), speed, margin, dt)
    rng = np.random.default_rng(0)
    for _ in range(300):
        angles = rng.uniform(-2.5, 2.5, 7)
        angles[rng.integers(7)] = rng.choice([lower[0] + margin, upper[1] - margin, 3.0])   # at and past a limit
        low, high = box.bounds(angles)
        np.testing.assert_array_equal(low, np.maximum(-speed, np.minimum((lower + margin - angles) / dt, 0.0)))
        np.testing.assert_array_equal(high, np.minimum(speed, np.maximum((upper - margin - angles) / dt, 0.0)))
        assert (low <= 0.0).all() and (high >= 0.0).all()
        # and Python's builtin min / max, signed zeros included (a joint exactly at its margin)
        builtin_low = [max(-s, min((lo + margin - a) / dt, 0.0)) for lo, s, a in zip(lower, speed, angles)]
        builtin_high = [min(s, max((up - margin - a) / dt, 0.0)) for up, s, a in zip(upper, speed, angles)]
        np.testing.assert_array_equal(np.signbit(low), np.signbit(builtin_low))
        np.testing.assert_array_equal(np.signbit(high), np.signbit(builtin_high))


def _numpy_same_goal(a, b):
    """The numpy definition: np.array_equal(equal_nan=True) term by term."""
    def same(x, y):
        return x is y if x is None or y is None else bool(np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True))
    return (all(same(getattr(a, t), getattr(b, t)) for t in ("ee_position", "ee_orientation", "base_position",
                                                               "base_heading", "joints"))
            and a.face_goal == b.face_goal and a.gripper == b.gripper and a.gains == b.gains
            and a.tolerance == b.tolerance)


def _numpy_same_target(a, b, tolerance=1e-3):
    """The numpy definition of same_target (nan_to_num of the differences, np.sign, np.all)."""
    from fg_engine.angles import wrap

    def close(x, y):
        if x is None or y is None:
            return x is y
        x, y = np.asarray(x, float), np.asarray(y, float)
        return bool(np.array_equal(np.isnan(x), np.isnan(y)) and np.all(np.abs(np.nan_to_num(x - y)) <= tolerance))
    if not all(close(getattr(a, t), getattr(b, t)) for t in ("ee_position", "ee_orientation", "base_position", "joints")):
        return False
    if (a.base_heading is None) != (b.base_heading is None) or a.face_goal != b.face_goal:
        return False
    if a.base_heading is not None and abs(wrap(a.base_heading - b.base_heading)) > tolerance:
        return False
    band = lambda g: 0.0 if abs(g) < 0.5 else np.sign(g)          # noqa: E731
    ga, gb = a.gains.as_array(), b.gains.as_array()
    return band(a.gripper) == band(b.gripper) and bool(np.all(np.abs(ga - gb) <= tolerance + 0.05 * np.abs(ga)))


def test_same_goal_and_same_target_equal_their_numpy_definitions_on_random_goal_pairs():
    from models.haif.goal_target import same_goal, same_target
    rng = np.random.default_rng(3)

    def goal():
        joints = rng.normal(size=7)
        joints[rng.random(7) < 0.3] = np.nan
        heading = float(rng.uniform(-3, 3)) if rng.random() < 0.4 else None
        return GoalSet(ee_position=rng.normal(size=3) if rng.random() < 0.6 else None,
                       ee_orientation=rng.normal(size=4) if rng.random() < 0.4 else None,
                       base_position=rng.normal(size=2) if rng.random() < 0.5 else None, base_heading=heading,
                       face_goal=heading is None and rng.random() < 0.5, joints=joints if rng.random() < 0.7 else None,
                       gripper=float(rng.choice([-1.0, 0.0, 0.3, 0.7, 1.0])),
                       gains=GoalGains(*rng.choice([0.5, 1.0, 2.0], size=5)))

    def nudged(g):
        """g with every term moved by about the tolerance (some within, some beyond it)."""
        shift = lambda v: None if v is None else v + rng.choice([0.0, 5e-4, 2e-3], size=np.shape(v))  # noqa: E731
        heading = None if g.base_heading is None else g.base_heading + float(rng.choice([0.0, 5e-4, 2e-3]))
        return GoalSet(ee_position=shift(g.ee_position), ee_orientation=g.ee_orientation,
                       base_position=shift(g.base_position), base_heading=heading, face_goal=g.face_goal,
                       joints=shift(g.joints), gripper=g.gripper, gains=g.gains)

    verdicts = []
    for _ in range(400):
        a = goal()
        b = goal() if rng.random() < 0.3 else (a if rng.random() < 0.2 else nudged(a))
        assert same_goal(a, b) == _numpy_same_goal(a, b)
        assert same_target(a, b) == _numpy_same_target(a, b)
        verdicts.append((same_goal(a, b), same_target(a, b)))
    assert {(True, True), (False, True), (False, False)} <= set(verdicts)
