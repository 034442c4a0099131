"""Every skill of an episode from its privileged TaskFacts, in the task level's control order.

    catalog = skill_catalog(facts, structure, FreeSpace(facts.floor), default_approaches())
    skills = declare_skills(model, catalog.skills, retried=catalog.retried, ...)
    link_approach(model, retry, skills, catalog.builders)
    link_navigation_goal(model, task.skill, catalog.navigation_goals, navigation)

A target's `front` (the side the robot works from) is its articulation's front when it lies
inside one, else the direction to the nearest floor the base can stand on. A target inside a
hinged articulation (the fridge) or higher than `top_grasp_limit` is grasped and placed from the
side whatever the approach says (a hand-down pre-grasp above about 1.0 m is out of the Fetch's
reach: 0.06 m short at 1.0 m from a 0.65 m stand, kinematically; side grasps at the fridge shelf
height, 1.26 m, reach from 0.5 to 0.8 m stands). Moves go to the first
approach's stand pose. Drawers are opened from their current joint position and closed from
`drawer_open`; the door is opened from its current position and closed from `door_open` (or its
current position when it starts open).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import partial
from typing import Callable, Sequence

import numpy as np

from fg_engine.angles import wrap

from models.agent.facts import ArticulationFacts, JointKind, TaskFacts
from models.goals import GoalSet
from models.navigation import FreeSpace
from models.pick_place.approaches import Approach, Grasp
from models.skills.articulation import (DRAWER_STAND, close_door, close_drawer, door_arc, door_stand, open_door,
                                       open_drawer, stand_before)
from models.skills.manipulation import WAYPOINT, front_towards_floor, move, pick, place, wait
from models.skills.posture import ARM_CARRY, ARM_REST
from models.skills.stands import StandCheck, feasible_approach
from models.skills.steps import Skill, SkillError, Step
from models.task.structure import WAIT, TaskStructure


@dataclass
class DoorClosing:
    """A door's close for the sighting to rebuild: the door, the angle (rad) its goal rows are
    built for now (written when they are rebuilt) and the close as a function of that angle."""

    door: ArticulationFacts
    built_for: float
    build: Callable[[float], Skill]


@dataclass
class SkillCatalog:
    """skills: one per task control state, in its order; builders: pick_i / place_i as functions of
    the approach; retried: their names; navigation_goals (n_skills, 3): stand pose (x, y, heading)
    of each move, NaN rows for the other skills; navigation_arms (n_skills, 7): the arm posture
    while driving (ARM_CARRY for a move to a place, ARM_REST otherwise); starts (n_targets, 3):
    where each pick's builder takes its object from (writable: models.skills.sighting moves it to
    where the object is seen); goals (n_targets, 3): each target's goal centre as the facts give it;
    closings: each door close's DoorClosing, by skill name."""

    skills: list[Skill]
    builders: dict[str, Callable[[Approach], Skill]]
    retried: list[str]
    navigation_goals: np.ndarray
    navigation_arms: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    closings: dict[str, DoorClosing] = field(default_factory=dict)


def _heading(vector: np.ndarray) -> float:
    return float(np.arctan2(vector[1], vector[0]))


def from_the_side(approach: Approach, pregrasp: float = 0.10) -> Approach:
    """The approach with a side grasp (same stand), for targets a top grasp cannot reach."""
    if approach.grasp is Grasp.SIDE:
        return approach
    return replace(approach, grasp=Grasp.SIDE, pregrasp=pregrasp)


def heading_held(skill: Skill) -> Skill:
    """The skill with the base heading of its first step (the stand) kept through every step that
    sets no base term: reaching into a drawer or the fridge from a folded arm otherwise swings the
    base round, the hand's yaw with it (the rolls are held level), and the pre-grasp never settles."""
    heading = skill.steps[0].goal.base_heading
    if heading is None:
        return skill

    def hold(step: Step) -> Step:
        if step.goal.base_position is not None or step.goal.base_heading is not None:
            return step
        return replace(step, goal=replace(step.goal, base_heading=heading))
    return skill.map_steps(hold)


def through_the_front(skill: Skill, front_point: np.ndarray, front: np.ndarray, margin: float = 0.12) -> Skill:
    """A pick or place inside a cabinet (the fridge) with the hand taken in and out through its
    opening: `in_front` (after `unfold`) puts the hand `margin` m before the opening's plane
    (through `front_point` (3,), outward normal `front` (3,)) level with the pre-grasp point, and
    `out` (before `fold`) brings it back there, so that neither the folding arm nor the unfolding
    one sweeps through the cabinet's walls and shelf edge; the recovery retreats there too."""
    names = [st.name for st in skill.steps]
    if "unfold" not in names or "fold" not in names or len(names) < names.index("unfold") + 2:
        raise SkillError(f"skill {skill.name!r} has no unfold ... fold steps to go through a front: {names}")
    inside = skill.steps[names.index("unfold") + 1].goal              # the pre-grasp / pre-place step
    pre = np.asarray(inside.ee_position, float)
    out = pre + (float(np.dot(np.asarray(front_point, float)[:2] - pre[:2], front[:2])) + margin) * np.append(front[:2], 0.0)
    heading = skill.steps[0].goal.base_heading
    # waypoints that the next step refines (as the pre-grasp): a shelf 1.26 m high was reached
    # 4 cm low, and the step timed out
    reach_in = Step("in_front", GoalSet(ee_position=out, ee_orientation=inside.ee_orientation,
                                        joints=inside.joints, base_heading=heading, tolerance=WAYPOINT))
    reach_out = Step("out", GoalSet(ee_position=out, base_heading=heading, tolerance=WAYPOINT))
    steps = []
    for st in skill.steps:
        if st.name == "fold":
            steps.append(reach_out)
        steps.append(st)
        if st.name == "unfold":
            steps.append(reach_in)
    recovery = skill.recovery
    if recovery is not None:            # not folded inside the cabinet: the hand comes out first
        recovery = replace(recovery, goal=GoalSet(ee_position=out, base_heading=heading, gripper=recovery.goal.gripper))
    return replace(skill, steps=tuple(steps), recovery=recovery)


def before_the_opening(art: ArticulationFacts, clearance: float,
                       shift: float = 0.3, max_shift: float = 0.15) -> Callable[[np.ndarray, Approach], Approach]:
    """For a target inside a hinged cabinet (the fridge): the approach whose stand lies `clearance` m
    out of the opening's plane (through the hinge, normal `art.front`) on the opening's centre line,
    shifted sideways by `shift` * sin(stand angle) (at most `max_shift` m: the retries' variety),
    the base facing the target. The folded arm reaches 0.6 m ahead of the base centre and 0.24 m to
    its right at shelf height: a stand measured from a target deep on the shelf drives it into the
    shelf's edge, and one in line with a target near the hinge puts it into the open door."""
    front = art.front[:2] / np.linalg.norm(art.front[:2])
    closed_handle = art.handle_at(0.0)[:2]
    centre = 0.5 * (art.anchor[:2] + closed_handle)
    side = np.array([-front[1], front[0]])

    def adapt(target: np.ndarray, approach: Approach) -> Approach:
        target = np.asarray(target, float)[:2]
        offset = float(np.clip(shift * np.sin(approach.stand_angle), -max_shift, max_shift))
        on_plane = centre + float(np.dot(art.anchor[:2] - centre, front)) * front
        stand = on_plane + clearance * front + offset * side
        delta = stand - target
        angle = float(np.arctan2(delta[1], delta[0]) - np.arctan2(front[1], front[0]))
        return replace(approach, stand_angle=float(wrap(angle)),
                       stand_distance=float(np.clip(np.linalg.norm(delta), 0.2, 1.5)))
    return adapt


def skill_catalog(facts: TaskFacts, structure: TaskStructure, space: FreeSpace, approaches: Sequence[Approach],
                  drawer_open: float = 0.45, door_open: float = 2.2, top_grasp_limit: float = 0.95,
                  cabinet_clearance: float = 0.70, stands: StandCheck | None = None,
                  place_stands: StandCheck | None = None, place_back: float = 0.2) -> SkillCatalog:
    """stands: moves a pick's or place's stand (outside the fridge) where the folded arm clears the
    furniture (models.skills.stands; place_stands, with the carry posture's arm, for places: default
    `stands`); None keeps every approach as it is. place_back (m): places on
    open surfaces stand this much farther back (the whole body closes the gap while it reaches)."""
    if len(structure.targets) != len(facts.targets):
        raise SkillError(f"structure has {len(structure.targets)} targets, facts {len(facts.targets)}")
    arts = {a.name: a for a in facts.articulations}
    first = approaches[0]

    def front(point: np.ndarray, inside: str | None) -> float:
        return _heading(arts[inside].front) if inside is not None else front_towards_floor(space, point[:2])

    def side_only(point: np.ndarray, inside: str | None) -> bool:
        return point[2] > top_grasp_limit or (inside is not None and arts[inside].kind is JointKind.HINGE)

    place_check = place_stands if place_stands is not None else stands

    def adapt(point: np.ndarray, inside: str | None, back: float = 0.0,
              check: StandCheck | None = stands) -> Callable[[Approach], Approach]:
        """back (m): stand that much farther from an open-surface target (a place: the object
        hanging from the folded hand must not meet the receptacle's edge on the way in)."""
        side = side_only(point, inside)
        if inside is not None and arts[inside].kind is JointKind.HINGE:
            stand = before_the_opening(arts[inside], cabinet_clearance)
            return lambda a: stand(point, from_the_side(a) if side else a)
        heading, chosen = front(point, inside), {}
        farther = back if inside is None else 0.0

        def adapted(a: Approach) -> Approach:
            # memoised: the approach link rebuilds every retried skill whenever the retry level runs
            if a not in chosen:
                b = replace(a, stand_distance=a.stand_distance + farther) if farther > 0.0 else a
                b = from_the_side(b) if side else b
                chosen[a] = b if check is None else feasible_approach(check, b, point, heading)
            return chosen[a]
        return adapted

    def while_open(point: np.ndarray, inside: str | None) -> np.ndarray:
        """Where a target inside a drawer is while the drawer is open (it rides along)."""
        if inside is None or arts[inside].kind is not JointKind.SLIDE:
            return point
        art = arts[inside]
        q_open = art.q if art.q >= art.open_at else drawer_open
        return point + art.handle_at(q_open) - art.handle_at(art.q)

    def through(inside: str | None) -> Callable[[Skill], Skill]:
        """The stand's heading kept through the skill (on open surfaces too: a free heading let the
        base swing while the arm reached, TidyHouse val 0-2 completed 3 stages without it, 5 with it);
        inside the fridge: in and out through its front."""
        if inside is None:
            return heading_held
        art = arts[inside]
        if art.kind is JointKind.HINGE:
            return lambda k: through_the_front(heading_held(k), art.anchor, art.front)
        return heading_held

    builders: dict[str, Callable[[Approach], Skill]] = {}
    goals: dict[str, np.ndarray] = {}
    starts = np.array([while_open(t.start, t.start_inside) for t in facts.targets], float).reshape(-1, 3)
    for i, t in enumerate(facts.targets):
        t = replace(t, start=starts[i].copy(), goal=while_open(t.goal, t.goal_inside))
        f_pick, f_place = front(t.start, t.start_inside), front(t.goal, t.goal_inside)
        a_pick, a_place = adapt(t.start, t.start_inside), adapt(t.goal, t.goal_inside, place_back, place_check)
        held_pick, held_place = through(t.start_inside), through(t.goal_inside)
        builders[f"pick_{i}"] = _last_built(lambda a, f=f_pick, i=i, ad=a_pick, h=held_pick: h(
            pick(f"pick_{i}", starts[i], f, ad(a))), lambda a, i=i: (a, starts[i].tobytes()))
        builders[f"place_{i}"] = _last_built(lambda a, t=t, f=f_place, i=i, ad=a_place, h=held_place: h(
            place(f"place_{i}", t.goal, f, ad(a))), lambda a: a)
        goals[f"move_to_pick_{i}"] = a_pick(first).stand(t.start, f_pick)
        holder = arts.get(t.start_inside)
        if holder is not None and holder.q < holder.open_at:
            # it is opened first, from its own stand (a drawer's pick stand is where the drawer will be,
            # the fridge's lies in the door's sweep); a drawer's move goes to the stand before the open
            # handle, where the pull ends and the close starts: the open's stand is a short drive ahead
            # (backing a short way onto a stand makes the diff drive turn on the spot)
            goals[f"move_to_pick_{i}"] = (stand_before(holder, drawer_open, DRAWER_STAND)
                                          if holder.kind is JointKind.SLIDE else door_stand(holder))
        goals[f"move_to_place_{i}"] = a_place(first).stand(t.goal, f_place)
    skills, closings = [], {}
    for name in structure.skills:
        kind, _, rest = name.partition("_")
        if name in builders:
            skills.append(builders[name](first))
        elif name in goals:
            skills.append(move(name, arm_while_driving(name)))
        elif name == WAIT:
            skills.append(wait(name))
        else:                                              # open_<articulation>, close_<articulation>
            art = arts[rest]
            if art.kind is JointKind.SLIDE:
                skills.append(open_drawer(name, art, art.q) if kind == "open" else close_drawer(name, art, drawer_open))
            else:
                opened = max(door_open, art.q)
                if kind == "open":
                    skills.append(open_door(name, art, art.q))
                else:
                    build = partial(_close_door_at, name, art, len(door_arc(opened)), opened)
                    closings[name] = DoorClosing(art, opened, build)
                    skills.append(build(opened))
    table = np.array([goals.get(name, [np.nan] * 3) for name in structure.skills], float)
    arms = np.array([arm_while_driving(name) for name in structure.skills], float)
    retried = [n for n in structure.skills if n in builders]
    facts_goals = np.array([t.goal for t in facts.targets], float).reshape(-1, 3)
    return SkillCatalog(skills, builders, retried, table, arms, starts, facts_goals, closings)


def _last_built(build: Callable[[Approach], Skill], inputs: Callable[[Approach], object]) -> Callable[[Approach], Skill]:
    """`build`, returning its last skill while `inputs(approach)` (everything the build reads: the
    approach, a pick's sighted start) is unchanged: the approach link rebuilds every retried skill
    whenever the retry level runs, mostly with the same approach (a skill took ~2 ms to build)."""
    last: list = [None, None]

    def built(approach: Approach) -> Skill:
        key = inputs(approach)
        if last[1] is None or key != last[0]:
            last[:] = [key, build(approach)]
        return last[1]
    return built


def _close_door_at(name: str, art: ArticulationFacts, points: int, facing: float, q: float) -> Skill:
    """The close of the door seen at q, with the steps and the base heading of the close built for
    the angle `facing` (a heading turned with the seen angle put the pull's last points out of reach)."""
    return close_door(name, art, q, arc=door_arc(q, points), facing=facing)


def arm_while_driving(skill: str) -> np.ndarray:
    """The arm's posture (7,) during a Move: carrying on the way to a place, folded otherwise."""
    return ARM_CARRY if skill.startswith("move_to_place") else ARM_REST
