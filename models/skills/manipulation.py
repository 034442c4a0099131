"""Pick, Place and Move as goal sequences (the seed paper's appendix, "Whole-body Skills").

Pick: stand (base at the approach's stand pose, arm folded) -> unfold (joint goal) -> pregrasp
(ee above / before the object, hand oriented for the grasp, rolls level) -> reach (ee at the
object centre, open) -> grasp (the gripper closed there; ends when grasped; a refused grasp takes
the detour reopen (the hand opened there) -> regrasp (closed again), which fails when refused
again) -> lift (ee `lift` above the object centre) -> fold (the carry posture, ARM_CARRY) -> back
up (the base BACK_UP m away from its stand; its timeout ends it too). Its recovery folds the arm
with the gripper open while the base backs to where back up goes, whatever failed (a stand the
base could not reach, a reach, a grasp), and starts over with the pick & place level's next
approach, also when it times out (an arm jammed against the furniture is freed by the drive to
the next stand; failing the skill there made the task level choose it again from the first
approach, and the same stand jammed it again); it fails the skill when that level gives up (no
approach left).
Place mirrors it at the goal: stand (arm in the carry posture) -> unfold -> preplace (above /
before the goal) -> lower (ee at the goal centre plus `drop` m) -> release (gripper open) ->
retreat (ee back at the preplace point) -> fold (rest) -> back up. Its recovery takes the carry
posture holding the object, backing away likewise. Lift and retreat constrain the position only
(with the hand orientation too, a side grasp's lift is out of the Fetch's reach by about 0.05 m
at table height).
The hand's waypoints that a next step refines are reached at WAYPOINT times the tolerance.
Move: one step, the arm folded (or carrying), ended by the navigation level's arrival (the
navigation level drives the base). Wait: fold the arm, ended once folded or by the timeout.
Every position is the end-effector point (0.08 m past gripper_link) in the world frame.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from models.goals import GoalSet
from models.navigation import FreeSpace
from models.pick_place.approaches import Approach, Grasp
from models.skills.posture import ARM_CARRY, ARM_READY, ARM_REST, hand_down, hand_pointing
from models.skills.steps import Signal, Skill, Step

FOLDED = GoalSet(joints=ARM_REST)
CARRYING = GoalSet(joints=ARM_CARRY)
#: the tolerance scale of the hand's waypoints that the next step refines (pre-grasp, lift,
#: pre-place, retreat): twice the controller's (the grasp closes from 0.15 m)
WAYPOINT = 2.0


def front_towards_floor(space: FreeSpace, xy: np.ndarray) -> float:
    """Heading (rad) from a target xy (2,) to the nearest floor the base can stand on: the `front`
    of a target on an open surface (0 when the target stands over such floor itself)."""
    delta = space.nearest_free(xy) - np.asarray(xy, float)[:2]
    if np.linalg.norm(delta) < space.grid.resolution:
        return 0.0
    return float(np.arctan2(delta[1], delta[0]))


def hand_for(approach: Approach, front: float) -> np.ndarray:
    """The grasp orientation: pointing down (fingers across the stand direction) or pointing from
    the stand towards the target."""
    inwards = -approach.stand_direction(front)
    if approach.grasp is Grasp.TOP:
        return hand_down(float(np.arctan2(inwards[1], inwards[0])))
    return hand_pointing(np.append(inwards, 0.0))


def _stand(approach: Approach, point: np.ndarray, front: float, arm: np.ndarray = ARM_REST) -> Step:
    """Drive to the approach's stand with the arm in posture `arm`, reached at WAYPOINT times the
    tolerance: the folded hand touching the furniture holds a joint 0.06 rad off its posture, and the
    arm unfolds from there anyway (a stand that is not reached at all still times out, and the pick
    & place level moves to the next approach)."""
    pose = approach.stand(point, front)
    return Step("stand", GoalSet(base_position=pose[:2], base_heading=pose[2], joints=arm, tolerance=WAYPOINT))


#: m the base backs away from its stand after a pick or a place: reaching pulls the base towards
#: the furniture, and turning on the spot against it jams the base (and the held object)
BACK_UP = 0.3


def _backed_up(approach: Approach, point: np.ndarray, front: float, arm: np.ndarray,
               gripper: float = 0.0) -> GoalSet:
    """The base BACK_UP m farther from the target than its stand, facing as there, the arm in `arm`."""
    pose = approach.stand(point, front)
    xy = pose[:2] + BACK_UP * approach.stand_direction(front)
    return GoalSet(base_position=xy, base_heading=pose[2], joints=arm, gripper=gripper)


def _back_up(approach: Approach, point: np.ndarray, front: float, arm: np.ndarray = ARM_REST) -> Step:
    """Back away from the stand; worth trying, not worth failing for: its timeout ends it too (a
    pick whose object is held is done although something behind the base stopped it)."""
    return Step("back_up", _backed_up(approach, point, front, arm), fails_on=(), also_ends_on=(Signal.TIMEOUT,))


def _back_off(approach: Approach, point: np.ndarray, front: float, arm: np.ndarray, gripper: float) -> Step:
    """The recovery: the arm into `arm` while the base backs away from the furniture (an arm jammed
    against it is freed so; folding in place left it pinned, and every stand after timed out). It
    fails (and so the skill) when the pick & place level gives up; its timeout ends it, into the
    next approach's stand, like its goal reached."""
    return Step("back_off", _backed_up(approach, point, front, arm, gripper),
                fails_on=(Signal.GIVE_UP,), also_ends_on=(Signal.TIMEOUT,))


def pick(name: str, target: np.ndarray, front: float, approach: Approach, lift: float = 0.10) -> Skill:
    """Pick the object whose centre is `target` (3,), the stand side at heading `front` (rad)."""
    target = np.asarray(target, float)
    hand = hand_for(approach, front)
    pre = approach.pregrasp_point(target, front)
    closed = GoalSet(ee_position=target, ee_orientation=hand, gripper=1.0)
    steps = (
        _stand(approach, target, front),
        Step("unfold", GoalSet(joints=ARM_READY)),
        Step("pregrasp", GoalSet(ee_position=pre, ee_orientation=hand, joints=ARM_READY, tolerance=WAYPOINT)),
        # the magic grasp takes the object nearest the hand: the hand goes to the target open, and
        # closes there (closing on the way in took a neighbour on crowded shelves and in drawers)
        Step("reach", GoalSet(ee_position=target, ee_orientation=hand)),
        # a grasp refused or not closing goes to the detour: it has no failure route of its own,
        # which would lead into the recovery as the regrasp's refusal does, and split the belief
        Step("grasp", closed, ends_on=Signal.GRASPED, fails_on=(),
             branches=((Signal.GRASP_FAILED, "reopen"), (Signal.TIMEOUT, "reopen"))),
        # any hand orientation
        Step("lift", GoalSet(ee_position=target + np.array([0.0, 0.0, lift]), tolerance=WAYPOINT)),
        Step("fold", CARRYING),
        _back_up(approach, target, front, ARM_CARRY),
    )
    # a refused grasp opens the hand where it is and closes it once more before the whole recovery
    # (fold, stand, unfold, pre-grasp, reach: over a hundred steps)
    detours = (Step("reopen", replace(closed, gripper=-1.0), then="regrasp"),
               Step("regrasp", closed, ends_on=Signal.GRASPED, fails_on=(Signal.GRASP_FAILED, Signal.TIMEOUT),
                    then="lift"))
    recovery = _back_off(approach, target, front, ARM_REST, gripper=-1.0)
    return Skill(name, steps, rest=CARRYING, recovery=recovery, detours=detours)


def place(name: str, goal: np.ndarray, front: float, approach: Approach, drop: float = 0.05) -> Skill:
    """Place the held object with its centre at `goal` (3,), the stand side at heading `front`."""
    goal = np.asarray(goal, float)
    hand = hand_for(approach, front)
    pre = approach.pregrasp_point(goal, front) + np.array([0.0, 0.0, drop])
    low = goal + np.array([0.0, 0.0, drop])
    steps = (
        _stand(approach, goal, front, ARM_CARRY),
        Step("unfold", GoalSet(joints=ARM_READY)),
        Step("preplace", GoalSet(ee_position=pre, ee_orientation=hand, joints=ARM_READY, tolerance=WAYPOINT)),
        # reached at WAYPOINT times the tolerance (the object lands within 0.15 m of its goal from
        # there): holding it on a fridge shelf the hand settled 5-6 cm off, and every lower timed out
        Step("lower", GoalSet(ee_position=low, ee_orientation=hand, tolerance=WAYPOINT)),
        Step("release", GoalSet(ee_position=low, ee_orientation=hand, gripper=-1.0, tolerance=WAYPOINT)),
        Step("retreat", GoalSet(ee_position=pre, tolerance=WAYPOINT)),
        # into the carry posture it came with (the rest posture's hand, 0.91 m high, lay on counters
        # and the fold timed out with the object placed); worth trying, not worth failing for
        Step("fold", CARRYING, fails_on=(), also_ends_on=(Signal.TIMEOUT,)),
        _back_up(approach, goal, front, ARM_CARRY),
    )
    recovery = _back_off(approach, goal, front, ARM_CARRY, gripper=0.0)
    return Skill(name, steps, rest=FOLDED, recovery=recovery)


def wait(name: str = "wait") -> Skill:
    """Fold the arm, then report (the task level looks again): ends when folded, or on the
    controller's timeout (a goal reached never times out, so a wait on its timeout alone never ended)."""
    return Skill(name, (Step("hold", FOLDED, ends_on=Signal.TIMEOUT, fails_on=(),
                             also_ends_on=(Signal.GOAL_REACHED,)),), rest=FOLDED)


def move(name: str, arm: np.ndarray = ARM_REST) -> Skill:
    """Drive to the navigation level's goal with the arm in posture `arm` (7,) (folded; ARM_CARRY
    holding an object); ends on arrival, fails on timeout."""
    posture = GoalSet(joints=arm)
    return Skill(name, (Step("navigate", posture, ends_on=Signal.ARRIVED),), rest=posture)
