"""Each skill's goal table for a fixed target, checked against hand-computed geometry."""
import numpy as np
import pytest

from models import quaternion as quat
from models.agent.facts import ArticulationFacts, JointKind
from models.pick_place import Approach, Grasp
from models.skills.articulation import close_drawer, open_drawer
from models.skills.manipulation import move, pick, place
from models.skills.posture import ARM_CARRY, ARM_REST
from models.skills.steps import Signal

X = np.array([1.0, 0.0, 0.0])


def _rows(skill):
    return {name.split(".", 1)[1]: goal for name, goal in zip(skill.state_names, skill.goals())}


def test_pick_from_the_front_with_a_top_grasp():
    target = np.array([1.0, 2.0, 0.8])
    rows = _rows(pick("pick_0", target, front=0.0, approach=Approach(0.0, stand_distance=0.65, pregrasp=0.15)))
    assert list(rows) == ["stand", "unfold", "pregrasp", "reach", "grasp", "lift", "fold", "back_up", "reopen",
                          "regrasp", "back_off", "done", "failed"]
    np.testing.assert_allclose(rows["stand"].base_position, [1.65, 2.0])
    assert np.cos(rows["stand"].base_heading) == pytest.approx(-1.0)    # facing the target (heading pi)
    np.testing.assert_allclose(rows["stand"].joints, ARM_REST)
    np.testing.assert_allclose(rows["pregrasp"].ee_position, [1.0, 2.0, 0.95])
    np.testing.assert_allclose(rows["grasp"].ee_position, target)
    np.testing.assert_allclose(rows["reach"].ee_position, target)
    assert rows["reach"].gripper == 0.0                                # open at the target, then closed
    assert rows["grasp"].gripper == 1.0 and rows["back_off"].gripper == -1.0
    # a refused grasp: the hand opens where it closed, then closes again there
    assert rows["reopen"].gripper == -1.0 and rows["regrasp"].gripper == 1.0
    for row in ("reopen", "regrasp"):
        np.testing.assert_allclose(rows[row].ee_position, target)
        np.testing.assert_allclose(rows[row].ee_orientation, rows["grasp"].ee_orientation)
    np.testing.assert_allclose(rows["lift"].ee_position, [1.0, 2.0, 0.90])     # lift: 0.10 m
    np.testing.assert_allclose(quat.rotate(rows["grasp"].ee_orientation, X), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(rows["fold"].joints, ARM_CARRY)                  # holding: the carry posture
    np.testing.assert_allclose(rows["back_off"].joints, ARM_REST)               # a failure: folded, hand open
    np.testing.assert_allclose(rows["back_up"].base_position, [1.95, 2.0])      # 0.3 m farther from the target
    np.testing.assert_allclose(rows["back_up"].joints, ARM_CARRY)
    assert rows["back_up"].base_heading == rows["stand"].base_heading
    skill = pick("pick_0", target, 0.0, Approach(0.0))
    grasp, (reopen, regrasp) = skill.steps[4], skill.detours
    assert grasp.ends_on is Signal.GRASPED and grasp.fails_on == ()
    assert grasp.branches == ((Signal.GRASP_FAILED, "reopen"), (Signal.TIMEOUT, "reopen"))
    assert (reopen.ends_on, reopen.then) == (Signal.GOAL_REACHED, "regrasp")
    assert (regrasp.ends_on, regrasp.then) == (Signal.GRASPED, "lift")
    assert Signal.GRASP_FAILED in regrasp.fails_on                  # refused twice: the whole recovery
    # a stand is where the arm unfolds from, reached loosely; one not reached times out into the recovery
    assert skill.steps[0].name == "stand" and skill.steps[0].goal.tolerance == 2.0
    assert skill.steps[0].fails_on == (Signal.TIMEOUT,)


def test_side_grasp_and_place_at_an_angle():
    target = np.array([0.0, 0.0, 1.0])
    side = Approach(np.pi / 2, stand_distance=0.6, grasp=Grasp.SIDE, pregrasp=0.1)
    rows = _rows(pick("pick_1", target, front=0.0, approach=side))
    np.testing.assert_allclose(rows["stand"].base_position, [0.0, 0.6], atol=1e-12)
    np.testing.assert_allclose(rows["pregrasp"].ee_position, [0.0, 0.1, 1.0], atol=1e-12)
    np.testing.assert_allclose(quat.rotate(rows["grasp"].ee_orientation, X), [0, -1, 0], atol=1e-12)
    goal = np.array([2.0, -1.0, 0.75])
    rows = _rows(place("place_1", goal, front=np.pi, approach=Approach(0.0, pregrasp=0.2), drop=0.05))
    assert list(rows)[:8] == ["stand", "unfold", "preplace", "lower", "release", "retreat", "fold", "back_up"]
    np.testing.assert_allclose(rows["stand"].base_position, [1.35, -1.0])
    np.testing.assert_allclose(rows["stand"].joints, ARM_CARRY)                 # arrives carrying
    # lowered and released within twice the hand's tolerance: the object lands well inside 0.15 m
    assert rows["lower"].tolerance == rows["release"].tolerance == 2.0 and rows["release"].gripper == -1.0
    # back into the carry posture (the rest posture's hand lies on counters); not worth failing for
    np.testing.assert_allclose(rows["fold"].joints, ARM_CARRY)
    fold = place("place_1", goal, np.pi, Approach(0.0)).steps[6]
    assert fold.name == "fold" and fold.fails_on == () and fold.ends(Signal.TIMEOUT)
    np.testing.assert_allclose(rows["back_off"].joints, ARM_CARRY)
    np.testing.assert_allclose(rows["lower"].ee_position, [2.0, -1.0, 0.8])
    assert rows["lower"].gripper == 0.0 and rows["release"].gripper == -1.0
    navigate = move("move_to_pick_1").steps[0]
    assert navigate.ends_on is Signal.ARRIVED and navigate.goal.base_position is None
    np.testing.assert_allclose(navigate.goal.joints, ARM_REST)
    np.testing.assert_allclose(move("move_to_place_1", ARM_CARRY).steps[0].goal.joints, ARM_CARRY)


def _drawer():
    return ArticulationFacts("drawer_0", JointKind.SLIDE, axis=X, anchor=[2.0, 0.0, 0.5], handle=[2.0, 0.0, 0.5],
                             front=X, q=0.0, open_at=0.4, closed_at=0.1, upper=0.5)


def test_drawer_pull_and_push_follow_the_slide_line():
    rows = _rows(open_drawer("open_drawer_0", _drawer(), q=0.0, q_open=0.45, standoff=0.1))
    assert list(rows)[:7] == ["stand", "approach", "reach", "grasp", "pull", "release", "back_off"]
    np.testing.assert_allclose(rows["stand"].base_position, [2.95, 0.0])          # 0.95 m before the handle
    assert np.cos(rows["stand"].base_heading) == pytest.approx(-1.0)               # facing it (heading pi)
    np.testing.assert_allclose(rows["approach"].ee_position, [2.1, 0.0, 0.5])
    np.testing.assert_allclose(rows["reach"].ee_position, [2.0, 0.0, 0.5])
    assert rows["reach"].gripper == 0.0 and rows["grasp"].gripper == 1.0         # at the handle before closing
    np.testing.assert_allclose(rows["grasp"].ee_position, [2.0, 0.0, 0.5])
    np.testing.assert_allclose(rows["pull"].ee_position, [2.45, 0.0, 0.5])
    np.testing.assert_allclose(rows["back_off"].ee_position, [2.55, 0.0, 0.5])
    np.testing.assert_allclose(quat.rotate(rows["grasp"].ee_orientation, X), -X, atol=1e-12)
    for step in ("approach", "reach", "grasp", "pull", "back_off"):             # square to the front, position free
        assert rows[step].base_position is None and np.cos(rows[step].base_heading) == pytest.approx(-1.0)
    by_default = _rows(open_drawer("open_drawer_0", _drawer(), q=0.0, standoff=0.1))
    np.testing.assert_allclose(by_default["pull"].ee_position, [2.5, 0.0, 0.5])   # to the end stop, upper = 0.5
    rows = _rows(close_drawer("close_drawer_0", _drawer(), q=0.45, standoff=0.1))
    # the open handle is grasped and pushed to the closed stop, as the pull takes it out
    assert list(rows)[:7] == ["stand", "approach", "reach", "grasp", "push", "release", "back_off"]
    np.testing.assert_allclose(rows["stand"].base_position, [3.4, 0.0])           # 0.95 m before the open handle
    np.testing.assert_allclose(rows["approach"].ee_position, [2.55, 0.0, 0.5])
    np.testing.assert_allclose(rows["grasp"].ee_position, [2.45, 0.0, 0.5])
    assert rows["reach"].gripper == 0.0 and rows["grasp"].gripper == 1.0 and rows["release"].gripper == -1.0
    np.testing.assert_allclose(rows["push"].ee_position, [2.0, 0.0, 0.5])
    assert rows["push"].ee_orientation is None and rows["push"].tolerance == 2.0  # the hand turns about the handle
    np.testing.assert_allclose(rows["back_off"].ee_position, [2.1, 0.0, 0.5])
