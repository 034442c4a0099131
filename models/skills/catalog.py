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

from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from models.agent.facts import JointKind, TaskFacts
from models.navigation import FreeSpace
from models.pick_place.approaches import Approach, Grasp
from models.skills.articulation import DRAWER_STAND, close_door, close_drawer, open_door, open_drawer, stand_before
from models.skills.manipulation import front_towards_floor, move, pick, place, wait
from models.skills.steps import Skill, SkillError, Step
from models.task.structure import WAIT, TaskStructure


@dataclass
class SkillCatalog:
    """skills: one per task control state, in its order; builders: pick_i / place_i as functions of
    the approach; retried: their names; navigation_goals (n_skills, 3): stand pose (x, y, heading)
    of each move, NaN rows for the other skills."""

    skills: list[Skill]
    builders: dict[str, Callable[[Approach], Skill]]
    retried: list[str]
    navigation_goals: np.ndarray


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

    def hold(step: Step | None) -> Step | None:
        if step is None or step.goal.base_position is not None or step.goal.base_heading is not None:
            return step
        return replace(step, goal=replace(step.goal, base_heading=heading))
    return replace(skill, steps=tuple(hold(s) for s in skill.steps), recovery=hold(skill.recovery))


def clear_of(front_point: np.ndarray, front: np.ndarray, clearance: float) -> Callable[[np.ndarray, Approach], Approach]:
    """For a target behind the plane through `front_point` (3,) with outward normal `front` (3,): the
    approach lengthened so that its base stand lies at least `clearance` m out of that plane (the
    fridge: a stand measured from a target deep on the shelf would put the base in the cabinet)."""
    def adapt(target: np.ndarray, approach: Approach) -> Approach:
        depth = float(np.dot(np.asarray(front_point, float)[:2] - np.asarray(target, float)[:2], front[:2]))
        angle = np.arctan2(front[1], front[0])
        outward = float(np.dot(approach.stand_direction(angle), front[:2]))
        needed = (depth + clearance) / max(outward, 0.1)
        return replace(approach, stand_distance=float(min(max(approach.stand_distance, needed), 1.5)))
    return adapt


def skill_catalog(facts: TaskFacts, structure: TaskStructure, space: FreeSpace, approaches: Sequence[Approach],
                  drawer_open: float = 0.45, door_open: float = 2.2, top_grasp_limit: float = 0.95,
                  cabinet_clearance: float = 0.38) -> SkillCatalog:
    if len(structure.targets) != len(facts.targets):
        raise SkillError(f"structure has {len(structure.targets)} targets, facts {len(facts.targets)}")
    arts = {a.name: a for a in facts.articulations}
    first = approaches[0]

    def front(point: np.ndarray, inside: str | None) -> float:
        return _heading(arts[inside].front) if inside is not None else front_towards_floor(space, point[:2])

    def side_only(point: np.ndarray, inside: str | None) -> bool:
        return point[2] > top_grasp_limit or (inside is not None and arts[inside].kind is JointKind.HINGE)

    def adapt(point: np.ndarray, inside: str | None) -> Callable[[Approach], Approach]:
        grasp = from_the_side if side_only(point, inside) else (lambda a: a)
        if inside is None or arts[inside].kind is not JointKind.HINGE:
            return grasp
        art = arts[inside]
        stand = clear_of(art.anchor, art.front, cabinet_clearance)
        return lambda a: stand(point, grasp(a))

    def while_open(point: np.ndarray, inside: str | None) -> np.ndarray:
        """Where a target inside a drawer is while the drawer is open (it rides along)."""
        if inside is None or arts[inside].kind is not JointKind.SLIDE:
            return point
        art = arts[inside]
        q_open = art.q if art.q >= art.open_at else drawer_open
        return point + art.handle_at(q_open) - art.handle_at(art.q)

    builders: dict[str, Callable[[Approach], Skill]] = {}
    goals: dict[str, np.ndarray] = {}
    for i, t in enumerate(facts.targets):
        t = replace(t, start=while_open(t.start, t.start_inside), goal=while_open(t.goal, t.goal_inside))
        f_pick, f_place = front(t.start, t.start_inside), front(t.goal, t.goal_inside)
        a_pick, a_place = adapt(t.start, t.start_inside), adapt(t.goal, t.goal_inside)
        held_pick = heading_held if t.start_inside is not None else (lambda k: k)
        held_place = heading_held if t.goal_inside is not None else (lambda k: k)
        builders[f"pick_{i}"] = lambda a, t=t, f=f_pick, i=i, ad=a_pick, h=held_pick: h(pick(f"pick_{i}", t.start, f, ad(a)))
        builders[f"place_{i}"] = lambda a, t=t, f=f_place, i=i, ad=a_place, h=held_place: h(
            place(f"place_{i}", t.goal, f, ad(a)))
        goals[f"move_to_pick_{i}"] = a_pick(first).stand(t.start, f_pick)
        drawer = arts.get(t.start_inside)
        if drawer is not None and drawer.kind is JointKind.SLIDE and drawer.q < drawer.open_at:
            # the drawer is opened first, from its own stand (the pick's stand is where the drawer will be)
            goals[f"move_to_pick_{i}"] = stand_before(drawer, drawer.q, DRAWER_STAND)
        goals[f"move_to_place_{i}"] = a_place(first).stand(t.goal, f_place)
    skills = []
    for name in structure.skills:
        kind, _, rest = name.partition("_")
        if name in builders:
            skills.append(builders[name](first))
        elif name in goals:
            skills.append(move(name))
        elif name == WAIT:
            skills.append(wait(name))
        else:                                              # open_<articulation>, close_<articulation>
            art = arts[rest]
            if art.kind is JointKind.SLIDE:
                skills.append(open_drawer(name, art, art.q) if kind == "open" else close_drawer(name, art, drawer_open))
            else:
                opened = max(door_open, art.q)
                skills.append(open_door(name, art, art.q) if kind == "open" else close_door(name, art, opened))
    table = np.array([goals.get(name, [np.nan] * 3) for name in structure.skills], float)
    retried = [n for n in structure.skills if n in builders]
    return SkillCatalog(skills, builders, retried, table)
