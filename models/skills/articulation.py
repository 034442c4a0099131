"""Opening and closing drawers and the fridge door by moving the handle along the joint's path.

The controller pulls and pushes; nothing writes joint state. Positions come from the privileged
ArticulationFacts (handle at the current joint position q, slide axis or hinge axis and anchor,
the front normal pointing into the room); `front_at(q)` turns with a door.

Drawer, open: stand (base DRAWER_STAND m before the handle, facing it) -> approach (ee `standoff`
in front of the handle, hand pointing at it) -> reach (ee at the handle) -> grasp (gripper closed;
ends when grasped) -> pull (ee to the handle's position at `q_open`, default the end stop: a
straight line along the slide axis) -> release -> back off; the base keeps facing the front with
its position free from approach on. Drawer, close: the same with the open handle, pushed to
its position at q = 0.
Door, open (the seed paper's PickFromFridge): stand (door_stand) -> approach, reach, grasp (the hand
pointing from the stand at the handle) -> arc (ee to the handle's positions at `arc` angles, the
base keeping the stand's heading; the grasp holds the handle by a point, the hand turns freely)
-> release -> back off -> clear (base round the free edge, `clear` m before the opening). Door, close: stand (base in front of the open door's outer face) ->
contact -> push (ee along the outer face's positions at `close` angles down to 0) -> back off
(not yet run on the simulated robot). Every skill lets go of the handle once done or failed.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from models.agent.facts import ArticulationFacts, JointKind
from models.goals import GoalSet
from models.skills.posture import ARM_READY, ARM_REST, hand_pointing
from models.skills.steps import Signal, Skill, SkillError, Step

FOLDED = GoalSet(joints=ARM_REST)
#: held once an articulation skill is done or failed: a failure mid-pull must not leave the handle welded
LET_GO = GoalSet(joints=ARM_REST, gripper=-1.0)
#: goal-reached tolerance scale of the arc's points: held by a point some 3 cm from the hand's
#: end-effector point, the pull settled 5-6 cm short of each, and every point waited out the
#: 5 s stall (aif: 150 ticks a point); twice the tolerance is 0.12 rad of the door's angle
ARC_TOLERANCE = 2.0
#: m from a drawer handle (0.75 m high) to the base centre: the hand level at the handle puts the
#: wrist flex joint 0.39 m behind it, and from closer stands the elbow would need more than its
#: 2.25 rad limit (at 0.65 m: 2.47 rad); at 0.95 m it bends 1.6 rad
DRAWER_STAND = 0.95


def door_stand(art: ArticulationFacts, out: float = 0.8, toward_hinge: float = 0.5) -> np.ndarray:
    """Base pose (3,) for opening a door: `out` m in front of its closed handle and `toward_hinge` m
    towards the hinge, facing the closed handle (tasks/handle_script's stand: 0.8 m out, 0.5 m
    over), so that the handle's arc swings past the base's side instead of into it."""
    front = art.front[:2] / np.linalg.norm(art.front[:2])
    handle = art.handle_at(0.0)[:2]
    lateral = np.array([-front[1], front[0]])
    lateral = lateral * np.sign(np.dot(art.anchor[:2] - handle, lateral))
    xy = handle + out * front + toward_hinge * lateral
    return np.array([xy[0], xy[1], np.arctan2(*(handle - xy)[::-1])])


def _kind(art: ArticulationFacts, kind: JointKind, what: str) -> None:
    if art.kind is not kind:
        raise SkillError(f"{what} needs a {kind.value}, but {art.name!r} is a {art.kind.value}")


def _at_handle(art: ArticulationFacts, q: float, offset: float) -> np.ndarray:
    """The point `offset` m in front of (+) or behind (-) the handle at joint position q (3,)."""
    return art.handle_at(q) + offset * art.front_at(q)


def _facing(art: ArticulationFacts, q: float) -> np.ndarray:
    return hand_pointing(-art.front_at(q))


def stand_before(art: ArticulationFacts, q: float, distance: float) -> np.ndarray:
    """Base pose (3,) x, y, heading `distance` m in front of the handle at joint position q, facing it."""
    front = art.front_at(q)
    xy = art.handle_at(q)[:2] + distance * front[:2]
    return np.array([xy[0], xy[1], np.arctan2(-front[1], -front[0])])


def _stand_before(art: ArticulationFacts, q: float, distance: float, **terms) -> GoalSet:
    """The goal set of stand_before's pose; `terms`: further goal terms (arm, hand)."""
    pose = stand_before(art, q, distance)
    return GoalSet(base_position=pose[:2], base_heading=float(pose[2]), **terms)


def _square_to(art: ArticulationFacts, q: float, **terms) -> GoalSet:
    """A goal set that keeps the base facing the front at q, its position free: the whole body
    backs or drives the base as the hand needs along the drawer's line (a position goal a short way
    off the base's line makes the diff drive turn towards it and swing the handle)."""
    front = art.front_at(q)
    return GoalSet(base_heading=float(np.arctan2(-front[1], -front[0])), **terms)


def _drawer_grasp(art: ArticulationFacts, q: float, standoff: float, stand: float) -> tuple[Step, ...]:
    """Stand before the drawer's handle at q, approach it, reach it and grasp it."""
    hand = _facing(art, q)
    return (
        Step("stand", _stand_before(art, q, stand, joints=ARM_REST)),
        Step("approach", _square_to(art, q, ee_position=_at_handle(art, q, standoff), ee_orientation=hand,
                                    joints=ARM_READY)),
        # the magic grasp welds the handle wherever it lies within 0.15 m of the hand, and the slide
        # carries that offset: the hand first goes to the handle (within the 4 cm goal tolerance)
        Step("reach", _square_to(art, q, ee_position=art.handle_at(q), ee_orientation=hand)),
        Step("grasp", _square_to(art, q, ee_position=art.handle_at(q), ee_orientation=hand, gripper=1.0),
             ends_on=Signal.GRASPED, fails_on=(Signal.GRASP_FAILED, Signal.TIMEOUT)),
    )


def _drawer_slide(art: ArticulationFacts, q: float, to: float, standoff: float, name: str) -> tuple[Step, ...]:
    """The held handle moved along the slide from q to joint position `to`, let go, and the hand backed
    off: the hand's position only (the magic grasp holds the handle by a point, so the hand turns
    about it under the load), reached at twice the tolerance (the handle lags the hand by a few cm)."""
    hand = _facing(art, q)
    return (
        Step(name, _square_to(art, q, ee_position=art.handle_at(to), tolerance=2.0)),
        Step("release", GoalSet(ee_position=art.handle_at(to), ee_orientation=hand, gripper=-1.0)),
        Step("back_off", _square_to(art, q, ee_position=_at_handle(art, to, standoff), ee_orientation=hand)),
    )


def open_drawer(name: str, art: ArticulationFacts, q: float, q_open: float | None = None,
                standoff: float = 0.10, stand: float = DRAWER_STAND) -> Skill:
    """q_open: where the pull takes the hand, as a joint position (default the end stop `art.upper`:
    the weld lags the hand by about 4 cm, and goal-reached allows 4 more, so the handle then lies
    past open_at, 0.4 of 0.5 m)."""
    _kind(art, JointKind.SLIDE, "open_drawer")
    q_open = art.upper if q_open is None else q_open
    steps = _drawer_grasp(art, q, standoff, stand) + _drawer_slide(art, q, q_open, standoff, "pull")
    return Skill(name, steps, rest=LET_GO)


def close_drawer(name: str, art: ArticulationFacts, q: float, standoff: float = 0.10, stand: float = DRAWER_STAND) -> Skill:
    """The handle is grasped and pushed to the closed stop, as open_drawer pulls it: an open hand
    pushing the handle slid off it (up or down) and the wrist then pressed on the counter's front."""
    _kind(art, JointKind.SLIDE, "close_drawer")
    steps = _drawer_grasp(art, q, standoff, stand) + _drawer_slide(art, q, 0.0, standoff, "push")
    return Skill(name, steps, rest=LET_GO)


def _letting_go(heading: float) -> list[Step]:
    """Release the handle and fold the arm, the base keeping `heading`. Once the door has moved, these
    steps end on their timeout too: a skill failed here made the task level open an open door again
    (its grasp at the closed handle then waited on nothing)."""
    return [Step("release", GoalSet(gripper=-1.0, base_heading=heading), fails_on=(), also_ends_on=(Signal.TIMEOUT,)),
            Step("back_off", GoalSet(joints=ARM_REST, base_heading=heading), fails_on=(),
                 also_ends_on=(Signal.TIMEOUT,))]


def _towards_handle(art: ArticulationFacts, q: float, pose: np.ndarray) -> np.ndarray:
    """Horizontal unit vector (3,) from the stand pose's position to the handle at q."""
    towards = np.append(art.handle_at(q)[:2] - pose[:2], 0.0)
    return towards / np.linalg.norm(towards)


def _take_handle(art: ArticulationFacts, q: float, pose: np.ndarray, heading: float, standoff: float,
                 pitch: float) -> list[Step]:
    """Stand at the door's stand `pose` facing `heading`, approach the handle at q, reach and grasp
    it. The hand points from the stand at the handle: with the arm's rolls level, the hand's
    direction is the arm's vertical plane, which passes through the shoulder (above the base
    centre); pitched `pitch` rad down, where the arm settles at the 1.3 m handle from this stand."""
    towards = _towards_handle(art, q, pose)
    hand = hand_pointing(towards - np.array([0.0, 0.0, np.tan(pitch)]))
    return [
        Step("stand", GoalSet(base_position=pose[:2], base_heading=heading, joints=ARM_REST)),
        # the approach point is a waypoint the reach refines, and the grasp takes the handle from
        # 0.15 m: neither fails the skill when the hand stalls short of it
        Step("approach", GoalSet(ee_position=art.handle_at(q) - standoff * towards, ee_orientation=hand,
                                 joints=ARM_READY, base_heading=heading, tolerance=ARC_TOLERANCE),
             fails_on=(), also_ends_on=(Signal.TIMEOUT,)),
        Step("reach", GoalSet(ee_position=art.handle_at(q), ee_orientation=hand, base_heading=heading),
             fails_on=(), also_ends_on=(Signal.TIMEOUT,)),
        Step("grasp", GoalSet(ee_position=art.handle_at(q), ee_orientation=hand, gripper=1.0, base_heading=heading),
             ends_on=Signal.GRASPED, fails_on=(Signal.GRASP_FAILED, Signal.TIMEOUT)),
    ]


def open_door(name: str, art: ArticulationFacts, q: float,
              arc: Sequence[float] = (0.45, 0.9, 1.35, 1.8),
              standoff: float = 0.10, clear: float = 1.4, pitch: float = 0.1) -> Skill:
    """arc: the door angles (rad) the hand pulls the handle through, in order."""
    _kind(art, JointKind.HINGE, "open_door")
    pose = door_stand(art)
    heading = float(pose[2])
    steps = _take_handle(art, q, pose, heading, standoff, pitch)
    # the magic grasp holds the handle by a point (robots.grasp): the hand turns freely against the
    # door, so the arc asks for the hand's position only, on the handle's circle about the hinge; the
    # base keeps the stand's heading, its position free (with neither held the whole body spun the
    # base round; with both, the diff drive fought the arm). An arc point the pull stalls short of
    # (the arm stretched, some 6 cm off) ends on its timeout: the next point pulls on from there.
    steps += [Step(f"arc_{k}", GoalSet(ee_position=art.handle_at(a), base_heading=heading, tolerance=ARC_TOLERANCE),
                   fails_on=(), also_ends_on=(Signal.TIMEOUT,)) for k, a in enumerate(arc)]
    steps += _letting_go(heading)
    # the arc leaves the base on the door's outer side, and the straight drive to a stand before the
    # opening would push the door shut: first round its free edge to `clear` m before the opening
    front = art.front[:2] / np.linalg.norm(art.front[:2])
    centre = 0.5 * (art.anchor[:2] + art.handle_at(0.0)[:2]) + clear * front
    steps.append(Step("clear", GoalSet(base_position=centre, base_heading=float(np.arctan2(-front[1], -front[0])),
                                       joints=ARM_REST), fails_on=(), also_ends_on=(Signal.TIMEOUT,)))
    return Skill(name, tuple(steps), rest=LET_GO)


def door_arc(q: float, points: int | None = None) -> tuple[float, ...]:
    """The angles (rad) a close pulls the handle through from q: every 0.45 rad below q, then 0; or,
    given `points`, that many even steps from q to 0 (a close rebuilt for the angle the door is seen
    at keeps its steps)."""
    if points is None:
        return tuple(float(a) for a in np.arange(q - 0.45, 0.2, -0.45)) + (0.0,)
    return tuple(float(a) for a in np.linspace(q, 0.0, int(points) + 1)[1:])


def close_door(name: str, art: ArticulationFacts, q: float, arc: Sequence[float] | None = None,
               standoff: float = 0.10, pitch: float = 0.1, facing: float | None = None) -> Skill:
    """Close the door open at about q (rad): from the open's stand, grasp its handle there and pull
    it back round the hinge through `arc` (default door_arc(q)). The last point is reached at the
    controller's own tolerance (0.06 rad of the door's angle; closed is <= 0.15). The base keeps
    facing the handle at `facing` (default q) throughout: the heading from which the pull's last
    points are in reach."""
    _kind(art, JointKind.HINGE, "close_door")
    arc = door_arc(q) if arc is None else tuple(arc)
    pose = door_stand(art)
    towards = _towards_handle(art, q if facing is None else facing, pose)
    heading = float(np.arctan2(towards[1], towards[0]))
    steps = _take_handle(art, q, pose, heading, standoff, pitch)
    steps += [Step(f"arc_{k}", GoalSet(ee_position=art.handle_at(a), base_heading=heading,
                                       tolerance=ARC_TOLERANCE if k + 1 < len(arc) else 1.0),
                   fails_on=(), also_ends_on=(Signal.TIMEOUT,)) for k, a in enumerate(arc)]
    steps += _letting_go(heading)
    return Skill(name, tuple(steps), rest=LET_GO)
