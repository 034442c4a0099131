"""Stage-wise progress: a stage counts only once every earlier stage has succeeded."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tasks.stages import Stage, WorldState


class StageTracker:
    """Advances through `stages` in order: each update, the current stage (and then the next ones)
    are checked against the state; a stage once achieved stays achieved."""

    def __init__(self, stages: Sequence[Stage]) -> None:
        if not stages:
            raise ValueError("StageTracker needs at least one stage")
        self.stages = tuple(stages)
        self.completed = 0

    @property
    def current(self) -> Stage | None:
        return self.stages[self.completed] if self.completed < len(self.stages) else None

    @property
    def success(self) -> bool:
        return self.completed == len(self.stages)

    def update(self, state: WorldState) -> int:
        """Check the state; returns the number of stages newly completed."""
        before = self.completed
        while self.current is not None and self.current.done(state):
            self.completed += 1
        return self.completed - before

    def flags(self) -> dict[str, bool]:
        return {stage.name: k < self.completed for k, stage in enumerate(self.stages)}


def stage_success_rates(flags: Sequence[Sequence[bool]]) -> np.ndarray:
    """Per stage, the fraction of episodes (rows of per-stage success flags) in which that stage
    and every stage before it succeeded. flags: (episodes, stages) -> rates (stages,)."""
    table = np.asarray(flags, dtype=bool)
    if table.ndim != 2 or table.shape[0] == 0:
        raise ValueError(f"stage flags must be a non-empty (episodes, stages) table, got shape {table.shape}")
    return np.cumprod(table, axis=1).mean(axis=0)
