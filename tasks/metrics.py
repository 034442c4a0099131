"""Stage-wise progress: a stage counts only once every earlier stage has succeeded.

Task success (what ends an episode) is stricter than the last stage being reached: every stage
has been completed in order AND the goal predicates (each Place and Close stage) still hold now,
so an object knocked off its goal after it was placed, or a door left open, is no success.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tasks.stages import FINAL, Stage, WorldState


class MetricsError(ValueError):
    """A stage list or a table of stage flags that cannot be scored."""


def goals_hold(stages: Sequence[Stage], state: WorldState) -> bool:
    """Whether every Place and Close stage's predicate holds in `state` now."""
    return all(stage.done(state) for stage in stages if isinstance(stage, FINAL))


class StageTracker:
    """Advances through `stages` in order: each update, the current stage (and then the next ones)
    are checked against the state; a stage once achieved stays achieved."""

    def __init__(self, stages: Sequence[Stage]) -> None:
        if not stages:
            raise MetricsError("StageTracker needs at least one stage")
        self.stages = tuple(stages)
        self.completed = 0

    @property
    def current(self) -> Stage | None:
        return self.stages[self.completed] if self.completed < len(self.stages) else None

    @property
    def finished(self) -> bool:
        """Every stage has been completed, in order."""
        return self.completed == len(self.stages)

    def update(self, state: WorldState) -> int:
        """Check the state; returns the number of stages newly completed."""
        before = self.completed
        while self.current is not None and self.current.done(state):
            self.completed += 1
        return self.completed - before

    def task_success(self, state: WorldState) -> bool:
        """Every stage completed in order and the goals (goals_hold) still hold in `state`."""
        return self.finished and goals_hold(self.stages, state)

    def flags(self) -> dict[str, bool]:
        return {stage.name: k < self.completed for k, stage in enumerate(self.stages)}


def stage_success_rates(flags: Sequence[Sequence[bool]]) -> np.ndarray:
    """Per stage, the fraction of episodes (rows of per-stage success flags) in which that stage
    and every stage before it succeeded. flags: (episodes, stages) -> rates (stages,)."""
    table = np.asarray(flags, dtype=bool)
    if table.ndim != 2 or table.shape[0] == 0:
        raise MetricsError(f"stage flags must be a non-empty (episodes, stages) table, got shape {table.shape}")
    return np.cumprod(table, axis=1).mean(axis=0)
