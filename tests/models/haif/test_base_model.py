"""The differential-drive base model and the arm-root prediction: finite-difference Jacobians
(shared harness), the kinematics against robots.base_drive's wheel odometry, and the events'
one-call root and ee pose against the g_e composition."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "fg_engine"))
from jacobian_harness import check_factor, check_function  # noqa: E402

from fg_engine import Gaussian  # noqa: E402
from fg_engine.continuous import Clamped, Composite, DynamicsFactor  # noqa: E402
from models import quaternion as quat  # noqa: E402
from models.haif.base import BasePoseFactor, BaseToRoot, DiffDrive, HeadingGoal  # noqa: E402
from models.haif.beliefs import PoseBelief, PoseFactor  # noqa: E402
from robots.base_drive import wheel_increments  # noqa: E402
from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION  # noqa: E402

RNG = np.random.default_rng(5)


def test_jacobians_of_base_functions_and_factors():
    """Every input of the drive, the sensed previous pose and wheels included (clamped in the model)."""
    drive = DiffDrive(WHEEL_RADIUS, WHEEL_SEPARATION)
    previous = [np.array([0.3, -0.2, 0.7]), np.array([1.0, -2.0])]
    check_function(drive, [np.array([1.4, -1.7])] + previous)
    to_root = BaseToRoot(np.array([-0.08, 0.02, 0.53]), quat.normalize(RNG.normal(size=4)))
    check_function(to_root, [np.array([0.4, 1.1, -2.3])])
    check_function(Composite(to_root, drive), [np.array([1.4, -1.7])] + previous)
    goal = HeadingGoal()
    goal.gain, goal.target[:] = 1.5, [2.0, 1.0]
    goal.face_goal = True
    goal.refresh(np.array([0.0, 0.0, 0.0]))
    assert np.isclose(goal.setpoint[2], np.arctan2(1.0, 2.0))      # faces the goal
    check_function(goal, [np.array([0.1, 0.2, 3.0])])                # heading error wrapped through +-pi

    wheels = Gaussian("wheels", dim=2, order=2, mean=RNG.normal(size=(2, 2)))
    pose = Gaussian("pose", dim=3, order=2, mean=RNG.normal(size=(2, 3)))
    pose.mean[0, 2] = 3.1                                            # near the wrap
    sensed_pose = Gaussian("sensed_pose", dim=3, order=1, mean=previous[0][None])
    sensed_wheels = Gaussian("sensed_wheels", dim=2, order=1, mean=previous[1][None])
    inputs = (wheels, sensed_pose, sensed_wheels)
    check_factor(BasePoseFactor("g_base", pose, inputs, drive, 50.0))
    root = PoseBelief("root")
    root.mean[0] = Composite(to_root, drive)(wheels.mean[0], *previous) + 0.01 * RNG.normal(size=7)
    check_factor(PoseFactor("g_root", root, inputs, Composite(to_root, drive), 20.0))
    check_factor(DynamicsFactor("base_goal", pose, [(goal, ())], 1.0))


def test_diff_drive_matches_wheel_odometry_for_straight_and_turning_moves():
    """robots.base_drive gives the wheel turns that roll the base from pose 0 to pose 1; the
    model's g_e maps them back (exactly for a straight move and a turn on the spot)."""
    start = np.array([0.5, -1.0, 0.4])
    for end in (start + [0.3 * np.cos(0.4), 0.3 * np.sin(0.4), 0.0], start + [0.0, 0.0, 0.6]):
        right, left = wheel_increments(*start, *end)
        predicted = DiffDrive(WHEEL_RADIUS, WHEEL_SEPARATION)(np.array([right, left]), start, np.zeros(2))
        np.testing.assert_allclose(predicted, end, atol=1e-12)


def test_fused_drive_kernel_equals_the_diff_drive_and_the_unicycle_conversion():
    """compiled_base_kernels._drive (numba twin) == DiffDrive == models.binding.unicycle per tick."""
    from models.binding import unicycle
    from models.haif.compiled_base_kernels import _drive
    drive = DiffDrive(WHEEL_RADIUS, WHEEL_SEPARATION)
    for _ in range(20):
        wheels, previous_wheels, previous = RNG.normal(size=2), RNG.normal(size=2), RNG.normal(size=3) * [1, 1, 3]
        X = np.r_[0.0, wheels]
        par = np.r_[previous, previous_wheels, WHEEL_RADIUS, WHEEL_SEPARATION]
        pose, jac = _drive(X, 1, par)
        np.testing.assert_allclose(pose, drive(wheels, previous, previous_wheels), rtol=0, atol=1e-15)
        np.testing.assert_allclose(jac, drive.jacobians(wheels, previous, previous_wheels)[0], rtol=0, atol=1e-15)
        forward, turn = unicycle(*(wheels - previous_wheels), WHEEL_RADIUS, WHEEL_SEPARATION)
        expected = previous + [forward * np.cos(previous[2]), forward * np.sin(previous[2]), turn]
        np.testing.assert_allclose(pose, expected, rtol=0, atol=1e-15)


def test_fused_root_kernel_equals_the_root_through_the_drive():
    """compiled_base_kernels._root_factor's prediction (-g on the root rows for a zero root belief,
    unit precisions and no wheel slots) == BaseToRoot(DiffDrive(...)), the general g_root."""
    from models.haif.compiled_base_kernels import _root_factor
    drive = DiffDrive(WHEEL_RADIUS, WHEEL_SEPARATION)
    for _ in range(10):
        wheels, previous_wheels, previous = RNG.normal(size=2), RNG.normal(size=2), RNG.normal(size=3) * [1, 1, 3]
        offset, offset_q = RNG.normal(size=3), quat.normalize(RNG.normal(size=4))
        X = np.r_[np.zeros(7), wheels]
        par = np.r_[previous, previous_wheels, WHEEL_RADIUS, WHEEL_SEPARATION, offset, offset_q, np.ones(7), 1.0]
        g = np.zeros(9)
        _root_factor(np.zeros((9, 9)), g, X, np.array([0, 7, 0, -10], np.int64), par)
        expected = Composite(BaseToRoot(offset, offset_q), drive)(wheels, previous, previous_wheels)
        np.testing.assert_allclose(-g[:7], expected, rtol=0, atol=1e-12)


def test_one_call_root_and_ee_pose_equal_the_g_e_composition():
    import sys as _sys
    from pathlib import Path as _Path
    _sys.path.insert(0, str(_Path(__file__).resolve().parent))
    from arms import ARMS, compiled
    from fg_engine import Graph
    from models.haif.arm import build_arm
    from models.haif.fast_kinematics import EEPose, planar_root
    from robots.chain import extract_chain

    offset, offset_q = np.array([-0.08, 0.02, 0.53]), quat.normalize(RNG.normal(size=4))
    for pose in RNG.normal(size=(5, 3)) * [1.0, 1.0, 3.0]:
        np.testing.assert_allclose(planar_root(pose, offset, offset_q), BaseToRoot(offset, offset_q)(pose), atol=1e-12)
    for name in sorted(ARMS):
        model, data, ee, root = compiled(name)
        chain = extract_chain(model, ee, root=root, data=data)
        graph = Graph()
        graph.add_level("l")
        arm, fast = build_arm(graph, chain, "l"), EEPose(chain)
        for _ in range(5):
            angles, root_pose = RNG.uniform(-2, 2, 7), np.r_[RNG.normal(size=3), quat.normalize(RNG.normal(size=4))]
            np.testing.assert_allclose(fast(angles, root_pose), arm.predicted_poses(angles, root_pose)[-1], atol=1e-12)
            base_pose = RNG.normal(size=3)
            np.testing.assert_array_equal(fast.on_base(angles, base_pose, offset, offset_q),
                                          fast(angles, planar_root(base_pose, offset, offset_q)))


def test_face_the_goal_heading_is_kept_near_the_goal():
    goal = HeadingGoal()
    goal.gain, goal.target[:], goal.face_goal = 1.0, [1.0, 1.0], True
    goal.refresh(np.array([0.5, 0.5, 2.0]))                          # fresh, within 0.15 m? no: 0.71 m away
    assert np.isclose(goal.setpoint[2], np.pi / 4)
    goal.refresh(np.array([0.95, 1.05, -1.0]))                       # within face_radius: heading kept
    assert np.isclose(goal.setpoint[2], np.pi / 4)
    goal.fresh = True                                                # a new goal set written right at it
    goal.refresh(np.array([1.05, 0.95, -1.0]))
    assert goal.setpoint[2] == -1.0                                  # the base's own heading


def test_drive_pull_saturates_at_the_lookahead_and_waits_for_the_heading():
    goal = HeadingGoal()
    goal.gain, goal.target[:], goal.face_goal = 1.0, [3.0, 4.0], True
    goal.mask[:] = [1.0, 1.0, 0.5]
    goal.refresh(np.array([0.0, 0.0, np.arctan2(4.0, 3.0)]))        # facing the goal, 5 m away
    np.testing.assert_allclose(goal.setpoint[:2], [0.6 * goal.lookahead, 0.8 * goal.lookahead])
    np.testing.assert_allclose(goal.weights, [1.0, 1.0, 0.5])
    goal.refresh(np.array([2.9, 3.9, 0.0]))                          # within the lookahead: the goal itself
    np.testing.assert_allclose(goal.setpoint[:2], [3.0, 4.0])
    goal.refresh(np.array([0.0, 0.0, np.arctan2(4.0, 3.0) + goal.turn_limit + 0.01]))
    np.testing.assert_allclose(goal.weights, [0.0, 0.0, 0.5])      # turn on the spot first
    half = np.arccos((1.0 + np.cos(goal.turn_limit)) / 2.0)          # halfway in cosine: a quarter of the pull
    goal.refresh(np.array([0.0, 0.0, np.arctan2(4.0, 3.0) - half]))
    np.testing.assert_allclose(goal.weights[:2], [0.25, 0.25])


def test_with_an_anchor_the_turn_share_blends_the_setpoint_towards_the_sensed_pose():
    """The share comes from the sensed heading, and what it withholds pulls the belief back to the
    sensed position: a blocked base whose belief has turned already must not drive on."""
    goal = HeadingGoal()
    goal.gain, goal.target[:], goal.face_goal = 1.0, [3.0, 4.0], True
    sensed = Clamped("sensed_pose", dim=3, order=1)
    goal.anchor = sensed
    bearing = np.arctan2(4.0, 3.0)
    sensed.mean[0] = [0.1, -0.1, bearing + goal.turn_limit + 0.01]   # the base has not turned yet
    goal.refresh(np.array([0.0, 0.0, bearing]))                      # the belief faces the goal
    np.testing.assert_allclose(goal.setpoint[:2], [0.1, -0.1])      # hold where the base is
    np.testing.assert_allclose(goal.weights, [1.0, 1.0, 1.0])
    half = np.arccos((1.0 + np.cos(goal.turn_limit)) / 2.0)          # a quarter of the drive's setpoint
    sensed.mean[0] = [0.0, 0.0, bearing - half]
    goal.refresh(np.array([0.0, 0.0, bearing]))
    np.testing.assert_allclose(goal.setpoint[:2], 0.25 * np.array([0.6, 0.8]) * goal.lookahead)
    sensed.mean[0] = [0.0, 0.0, bearing]                             # facing it: the full lookahead
    goal.refresh(np.array([0.0, 0.0, bearing + 1.0]))
    np.testing.assert_allclose(goal.setpoint[:2], np.array([0.6, 0.8]) * goal.lookahead)


def test_backing_into_a_goal_goes_on_while_it_stays_behind():
    goal = HeadingGoal()
    goal.gain, goal.target[:] = 1.0, [0.0, -0.3]
    goal.mask[:] = [1.0, 1.0, 0.5]
    goal.final_heading = np.pi / 2                                   # facing +y, the goal straight behind
    goal.refresh(np.array([0.0, 0.0, np.pi / 2]))
    assert goal.setpoint[2] == pytest.approx(np.pi / 2)              # backs, keeping the heading
    goal.refresh(np.array([0.12, -0.1, np.pi / 2]))                  # the goal now 31 degrees off straight behind
    assert goal.setpoint[2] == pytest.approx(np.pi / 2)              # still backing (hysteresis)
    fresh = HeadingGoal()
    fresh.gain, fresh.target[:], fresh.final_heading = 1.0, [0.0, -0.3], np.pi / 2
    fresh.refresh(np.array([0.12, -0.1, np.pi / 2]))                 # starting there: drives facing it
    assert fresh.setpoint[2] == pytest.approx(np.arctan2(-0.2, -0.12))


def test_the_compiled_hypot_of_the_heading_goal_is_numpys_bit_for_bit():
    from models.haif.base import _hypot
    rng = np.random.default_rng(0)
    x = rng.normal(size=20000) * 10.0 ** rng.integers(-4, 3, 20000)
    y = rng.normal(size=20000) * 10.0 ** rng.integers(-4, 3, 20000)
    got = np.array([_hypot(a, b) for a, b in zip(x.tolist(), y.tolist())])
    np.testing.assert_array_equal(got, np.hypot(x, y))
