"""What the task POMDP is declared over: targets, articulated receptacles, and the names of its
states and skills. Built from the privileged TaskFacts (`from_facts`) or by hand (tests).
"""
from __future__ import annotations

from dataclasses import dataclass

from models.agent.facts import TaskFacts

OBJECT_STATES = ("at_start", "held", "at_goal")
DOOR_STATES = ("closed", "open")
#: the skill that changes nothing (chosen once the task is done; see Preferences.effort)
WAIT = "wait"
#: the kinds of the skills that work an articulation, each named "<kind>_<articulation>"
ARTICULATION_SKILLS = ("open", "close")
#: outcomes of a target's access modality (a target that starts inside an articulation)
ACCESS_OUTCOMES = ("waiting_closed", "waiting_open", "out")


def skill_kind(name: str) -> str:
    """The kind a skill's name (or a skill-level state's, e.g. 'open_fridge_door.back_off') starts
    with: move, pick, place, open, close or wait."""
    return name.partition("_")[0]


class TaskStructureError(ValueError):
    """A malformed task structure (unknown articulation, no targets)."""


@dataclass(frozen=True)
class ArticulationSpec:
    """name; opened: whether it starts open; close_at_end: whether the task prefers it closed."""

    name: str
    opened: bool = False
    close_at_end: bool = True


@dataclass(frozen=True)
class TargetSpec:
    """start_inside / goal_inside: index of the articulation holding the start / goal, or None."""

    start_inside: int | None = None
    goal_inside: int | None = None


@dataclass(frozen=True)
class TaskStructure:
    targets: tuple[TargetSpec, ...]
    articulations: tuple[ArticulationSpec, ...] = ()

    def __post_init__(self) -> None:
        if not self.targets:
            raise TaskStructureError("a task needs at least one target")
        for i, t in enumerate(self.targets):
            for inside in (t.start_inside, t.goal_inside):
                if inside is not None and not 0 <= inside < len(self.articulations):
                    raise TaskStructureError(f"target {i} lies inside articulation {inside}, "
                                             f"but there are {len(self.articulations)}")

    @property
    def robot_states(self) -> tuple[str, ...]:
        return ("elsewhere",) + tuple(f"{w}_{i}" for i in range(len(self.targets)) for w in ("pick", "place"))

    @property
    def hand_states(self) -> tuple[str, ...]:
        return ("empty",) + tuple(f"holding_{i}" for i in range(len(self.targets)))

    @property
    def skills(self) -> tuple[str, ...]:
        per_target = tuple(f"{s}_{i}" for i in range(len(self.targets))
                           for s in ("move_to_pick", "pick", "move_to_place", "place"))
        doors = tuple(f"{s}_{a.name}" for a in self.articulations for s in ARTICULATION_SKILLS)
        return per_target + doors + (WAIT,)

    def places_of(self, j: int) -> tuple[str, ...]:
        """robot_at states from which articulation j is opened and closed (its targets' stands)."""
        out = [f"pick_{i}" for i, t in enumerate(self.targets) if t.start_inside == j]
        out += [f"place_{i}" for i, t in enumerate(self.targets) if t.goal_inside == j]
        return tuple(out)


def from_facts(facts: TaskFacts, close_at_end: bool | None = None) -> TaskStructure:
    """The structure of an episode: articulations that hold a target's start or goal (others play
    no part); an articulation counts as open when its joint is past its open threshold, and is
    preferred closed at the end when it starts closed (`close_at_end` overrides)."""
    used = [a for a in facts.articulations
            if any(a.name in (t.start_inside, t.goal_inside) for t in facts.targets)]
    index = {a.name: j for j, a in enumerate(used)}
    arts = tuple(ArticulationSpec(a.name, opened=a.q >= a.open_at,
                                  close_at_end=(a.q < a.open_at) if close_at_end is None else close_at_end)
                 for a in used)
    targets = tuple(TargetSpec(index.get(t.start_inside), index.get(t.goal_inside)) for t in facts.targets)
    return TaskStructure(targets, arts)
