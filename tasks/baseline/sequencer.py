"""The fixed task sequencer: the benchmark's stage list, in order, as a list of skills.

The skills are the active-inference agent's own goal sequences (models.skills.catalog: pick /
place / move from models.skills.manipulation with the first default approach, the articulation
skills from models.skills.articulation), chosen by stage instead of by planning:
- pick target i: move_to_pick_i, pick_i;   place target i: move_to_place_i, place_i;
- open / close an articulation: a move to the stand of the target it holds (for an open the next
  stage's target inside it, for a close the last one), then open_<name> / close_<name>.
A Move to the stand the last Move went to is left out (the skills in between act from there).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from models.agent.facts import StageFacts, StageKind, TaskFacts
from models.navigation import FreeSpace
from models.pick_place.approaches import default_approaches
from models.skills.catalog import skill_catalog
from models.skills.manipulation import front_towards_floor, pick
from models.skills.steps import Skill
from models.task.structure import from_facts


class SequenceError(ValueError):
    """A stage the sequencer cannot turn into skills."""


@dataclass(frozen=True)
class PlannedSkill:
    """skill: the goal sequence; stage: the benchmark stage it serves; navigation_goal (3,) x, y,
    heading of a Move (None for the others); for a pick, expected (3,): the object's centre in the
    facts, and at(point) the same pick rebuilt for the object sensed at `point` (3,)."""

    skill: Skill
    stage: str
    navigation_goal: np.ndarray | None = None
    expected: np.ndarray | None = None
    at: Callable[[np.ndarray], Skill] | None = None


def _stand_of(facts: TaskFacts, stages: tuple[StageFacts, ...], k: int, articulation: str) -> str:
    """robot_at place ("pick_i" / "place_i") from which stage k opens or closes `articulation`."""
    def place(stage: StageFacts) -> str | None:
        if stage.target is None:
            return None
        target = facts.targets[stage.target]
        if stage.kind is StageKind.PICK and target.start_inside == articulation:
            return f"pick_{stage.target}"
        if stage.kind is StageKind.PLACE and target.goal_inside == articulation:
            return f"place_{stage.target}"
        return None
    order = list(stages[k + 1:]) + list(reversed(stages[:k]))
    if stages[k].kind is StageKind.CLOSE:
        order = list(reversed(stages[:k])) + list(stages[k + 1:])
    for stage in order:
        found = place(stage)
        if found is not None:
            return found
    for i, target in enumerate(facts.targets):          # no stage names its target: any target inside it
        if target.start_inside == articulation:
            return f"pick_{i}"
        if target.goal_inside == articulation:
            return f"place_{i}"
    raise SequenceError(f"stage {stages[k].name!r}: no target lies inside {articulation!r}, so there is no stand")


def plan_skills(facts: TaskFacts, space: FreeSpace) -> list[PlannedSkill]:
    """The skills, in order, that carry out facts.stages one after the other."""
    structure = from_facts(facts)
    catalog = skill_catalog(facts, structure, space, default_approaches())
    by_name = {skill.name: (skill, goal) for skill, goal in zip(catalog.skills, catalog.navigation_goals)}

    first = default_approaches()[0]

    def planned(name: str, stage: StageFacts) -> PlannedSkill:
        if name not in by_name:
            raise SequenceError(f"stage {stage.name!r} needs skill {name!r}, which the catalog lacks")
        skill, goal = by_name[name]
        if stage.kind is StageKind.PICK and name.startswith("pick_"):     # the catalog's front, as in its pick
            target = facts.targets[stage.target]
            inside = target.start_inside
            front = (float(np.arctan2(*facts.articulation(inside).front[1::-1])) if inside is not None
                     else front_towards_floor(space, target.start[:2]))
            return PlannedSkill(skill, stage.name, expected=target.start.copy(),
                                at=lambda point, name=name, front=front: pick(name, point, front, first))
        return PlannedSkill(skill, stage.name, None if np.isnan(goal).all() else goal.copy())

    plan: list[PlannedSkill] = []

    def move_to(where: str, stage: StageFacts) -> None:
        moves = [p.skill.name for p in plan if p.navigation_goal is not None]
        if not moves or moves[-1] != f"move_to_{where}":        # not standing there already
            plan.append(planned(f"move_to_{where}", stage))

    for k, stage in enumerate(facts.stages):
        if stage.kind in (StageKind.PICK, StageKind.PLACE):
            where = f"{stage.kind.value}_{stage.target}"
            move_to(where, stage)
            plan.append(planned(where, stage))
        else:
            move_to(_stand_of(facts, facts.stages, k, stage.articulation), stage)
            plan.append(planned(f"{stage.kind.value}_{stage.articulation}", stage))
    return plan
