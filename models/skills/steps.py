"""Skills as goal sequences: the plain data the skill level is declared from.

A `Step` is one goal set for the whole-body controller and the signal that ends it; a `Skill` is
an ordered tuple of steps, optionally with a `recovery` step that a failure (grasp failed,
timeout) leads into and that leads back to the first step (a retry, with the approach the
pick & place level has moved to). A skill without recovery fails on those signals.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from models.goals import GoalSet


class Signal(Enum):
    """What ends or fails a step: the controller's events, the navigation level's arrival and the
    pick & place level's give-up."""

    GOAL_REACHED = "goal_reached"
    GRASPED = "grasped"
    GRASP_FAILED = "grasp_failed"
    TIMEOUT = "timeout"
    ARRIVED = "arrived"
    GIVE_UP = "give_up"              # the pick & place level ran out of approaches


class SkillError(ValueError):
    """A malformed step or skill."""


@dataclass(frozen=True)
class Step:
    """goal: the goal set of the step; ends_on: the signal that completes it; also_ends_on: more
    signals that complete it (a step worth trying but not worth failing for ends on its timeout
    too); fails_on: signals that fail it (into the skill's recovery, or its failed state)."""

    name: str
    goal: GoalSet
    ends_on: Signal = Signal.GOAL_REACHED
    fails_on: tuple[Signal, ...] = (Signal.TIMEOUT,)
    also_ends_on: tuple[Signal, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.goal, GoalSet):
            raise SkillError(f"step {self.name!r}: goal must be a GoalSet, got {type(self.goal).__name__}")
        both = {self.ends_on, *self.also_ends_on} & set(self.fails_on)
        if both:
            raise SkillError(f"step {self.name!r} both ends and fails on {sorted(s.value for s in both)}")

    def ends(self, signal: Signal) -> bool:
        """Whether `signal` completes the step."""
        return signal is self.ends_on or signal in self.also_ends_on

    def listens(self) -> tuple[Signal, ...]:
        return (self.ends_on, *self.also_ends_on, *self.fails_on)


@dataclass(frozen=True)
class Skill:
    """name: unique in the level (the task level's control names it); steps: in order; recovery:
    entered on a failure, ends back at steps[0]; rest: the goal held once the skill is done or failed."""

    name: str
    steps: tuple[Step, ...]
    rest: GoalSet = field(default_factory=GoalSet)
    recovery: Step | None = None

    def __post_init__(self) -> None:
        if not self.steps:
            raise SkillError(f"skill {self.name!r} has no steps")
        names = [s.name for s in self.steps] + ([self.recovery.name] if self.recovery else [])
        if len(set(names)) != len(names) or {"done", "failed"} & set(names):
            raise SkillError(f"skill {self.name!r}: step names must be unique and not 'done' / 'failed': {names}")

    @property
    def state_names(self) -> list[str]:
        """The skill's states in the level: its steps, [recovery], done, failed."""
        tail = [self.recovery.name] if self.recovery else []
        return [f"{self.name}.{n}" for n in [s.name for s in self.steps] + tail + ["done", "failed"]]

    def goals(self) -> list[GoalSet]:
        """One goal set per state_names entry."""
        tail = [self.recovery.goal] if self.recovery else []
        return [s.goal for s in self.steps] + tail + [self.rest, self.rest]
