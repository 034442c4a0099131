"""Skills as goal sequences: the plain data the skill level is declared from.

A `Step` is one goal set for the whole-body controller and the signal that ends it; a `Skill` is
an ordered tuple of steps, optionally with a `recovery` step that a failure (grasp failed,
timeout) leads into and that leads back to the first step (a retry, with the approach the
pick & place level has moved to). A skill without recovery fails on those signals.
A step may also branch: a signal in its `branches` leads to a named state of the skill, e.g. a
refused grasp to a `detour` (steps off the main line, each ending into the state its `then`
names) that opens the hand and closes it again where it is, before the whole recovery.
`Skill.routes()` is the resulting state machine, the one the skill level is declared from.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Callable, NamedTuple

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
    too); fails_on: signals that fail it (into the skill's recovery, or its failed state);
    then: the state its ending leads to (None: the next step in line; a detour must name one);
    branches: (signal, state name) pairs, a signal that leads elsewhere in the skill.

    The skill level's likelihood of a signal is one of the new state only, so a step must not have
    two routes whose targets are both entered on one signal (Skill checks it)."""

    name: str
    goal: GoalSet
    ends_on: Signal = Signal.GOAL_REACHED
    fails_on: tuple[Signal, ...] = (Signal.TIMEOUT,)
    also_ends_on: tuple[Signal, ...] = ()
    then: str | None = None
    branches: tuple[tuple[Signal, str], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.goal, GoalSet):
            raise SkillError(f"step {self.name!r}: goal must be a GoalSet, got {type(self.goal).__name__}")
        groups = [{self.ends_on, *self.also_ends_on}, set(self.fails_on), {s for s, _ in self.branches}]
        if sum(len(g) for g in groups) != len(set().union(*groups)) or len(self.branches) != len(groups[2]):
            branches = [(s.value, t) for s, t in self.branches]
            raise SkillError(f"step {self.name!r}: a signal may end, fail or branch a step, only one of "
                             f"these and once: ends {sorted(s.value for s in groups[0])}, fails "
                             f"{sorted(s.value for s in groups[1])}, branches {branches}")

    def ends(self, signal: Signal) -> bool:
        """Whether `signal` completes the step."""
        return signal is self.ends_on or signal in self.also_ends_on

    def leaves_on(self) -> tuple[Signal, ...]:
        """The signals that fail or branch it (a sequence without detours fails on all of them)."""
        return (*self.fails_on, *(s for s, _ in self.branches))

    def listens(self) -> tuple[Signal, ...]:
        return (self.ends_on, *self.also_ends_on, *self.leaves_on())


class Route(NamedTuple):
    """One way out of a state, as indices into Skill.state_names: on any of `signals` to `target`;
    kind: "end" (the step's ending), "fail" (its failure) or "branch"."""

    target: int
    signals: frozenset
    kind: str


@dataclass(frozen=True)
class Skill:
    """name: unique in the level (the task level's control names it); steps: in order; recovery:
    entered on a failure, ends back at steps[0]; detours: steps off the line, entered by a branch;
    rest: the goal held once the skill is done or failed."""

    name: str
    steps: tuple[Step, ...]
    rest: GoalSet = field(default_factory=GoalSet)
    recovery: Step | None = None
    detours: tuple[Step, ...] = ()

    def __post_init__(self) -> None:
        if not self.steps:
            raise SkillError(f"skill {self.name!r} has no steps")
        names = [s.name for s in self.all_steps()]
        if len(set(names)) != len(names) or {"done", "failed"} & set(names):
            raise SkillError(f"skill {self.name!r}: step names must be unique and not 'done' / 'failed': {names}")
        known = set(names) | {"done", "failed"}
        for step in self.all_steps():
            targets = [t for _, t in step.branches] + ([step.then] if step.then is not None else [])
            if set(targets) - known:
                raise SkillError(f"skill {self.name!r}, step {step.name!r}: no state named "
                                 f"{sorted(set(targets) - known)}; states are {sorted(known)}")
        for detour in self.detours:
            if detour.then is None:
                raise SkillError(f"skill {self.name!r}: detour {detour.name!r} must say where it leads (then=...)")
        self._check_unambiguous()

    def _check_unambiguous(self) -> None:
        """A signal on one route of a step must lead into none of its other routes' targets: the
        belief after it would be split between them (they are told apart by the new state only)."""
        routes = self.routes()
        entered = {}                                 # target -> signals that lead into it
        for out in routes:
            for route in out:
                entered.setdefault(route.target, set()).update(route.signals)
        names = self.state_names
        for step, out in zip(self.all_steps(), routes):
            for a in out:
                for b in out:
                    shared = a.signals & entered[b.target] if a.target != b.target else set()
                    if shared:
                        raise SkillError(
                            f"skill {self.name!r}, step {step.name!r}: {sorted(x.value for x in shared)} leads to "
                            f"{names[a.target]!r} and also enters {names[b.target]!r}, another of its routes")

    def all_steps(self) -> list[Step]:
        """Steps, detours, [recovery]: state_names' order, without done and failed."""
        return list(self.steps) + list(self.detours) + ([self.recovery] if self.recovery else [])

    @property
    def state_names(self) -> list[str]:
        """The skill's states in the level: its steps, its detours, [recovery], done, failed."""
        return [f"{self.name}.{n}" for n in [s.name for s in self.all_steps()] + ["done", "failed"]]

    def goals(self) -> list[GoalSet]:
        """One goal set per state_names entry."""
        return [s.goal for s in self.all_steps()] + [self.rest, self.rest]

    def map_steps(self, change: Callable[[Step], Step]) -> "Skill":
        """The skill with `change` applied to every step, detour and the recovery."""
        return replace(self, steps=tuple(change(s) for s in self.steps),
                       detours=tuple(change(s) for s in self.detours),
                       recovery=None if self.recovery is None else change(self.recovery))

    def routes(self) -> list[list[Route]]:
        """The ways out of each state but done and failed (state_names' order). A step in line
        ends into the next one (done after the last), a detour into its `then`, the recovery into
        the first step; a failure leads into the recovery (failed without one, or from the
        recovery itself); a branch where it names."""
        own = self.all_steps()
        index = {s.name: k for k, s in enumerate(own)}
        done, failed = len(own), len(own) + 1
        index.update(done=done, failed=failed)
        recovery = index[self.recovery.name] if self.recovery else None
        out = []
        for k, step in enumerate(own):
            if step.then is not None:
                after = index[step.then]
            elif step is self.recovery:
                after = 0
            else:
                after = k + 1 if k + 1 < len(self.steps) else done
            on_fail = failed if recovery is None or step is self.recovery else recovery
            routes = [Route(after, frozenset({step.ends_on, *step.also_ends_on}), "end")]
            if step.fails_on:
                routes.append(Route(on_fail, frozenset(step.fails_on), "fail"))
            for target in dict.fromkeys(t for _, t in step.branches):
                routes.append(Route(index[target], frozenset(s for s, t in step.branches if t == target), "branch"))
            out.append(routes)
        return out
