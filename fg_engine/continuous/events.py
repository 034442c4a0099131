"""Upward events of a continuous level: a goal reached, a grasp that failed."""
from __future__ import annotations

from typing import Callable

from fg_engine.errors import ModelError
from fg_engine.events import Event
from fg_engine.graph import Graph
from fg_engine.level import EventSource


class GoalReached(EventSource):
    """Emits Event(modality, observation) once the goal error stays below `threshold` for
    `ticks` consecutive runs of the level; re-arms when the error rises above it again (or on
    `reset`, e.g. when a new goal is set). error: graph -> float (e.g. end-effector distance)."""

    def __init__(self, modality: str, error: Callable[[Graph], float], threshold: float, ticks: int,
                 observation: int = 0, source: str = "") -> None:
        if threshold <= 0 or ticks < 1:
            raise ModelError(f"GoalReached({modality!r}) needs threshold > 0 and ticks >= 1")
        self.modality, self.error, self.threshold, self.ticks = modality, error, float(threshold), int(ticks)
        self.observation, self.source = observation, source
        self.count, self.fired = 0, False

    def reset(self) -> None:
        self.count, self.fired = 0, False

    def poll(self, graph: Graph) -> list[Event]:
        if self.error(graph) >= self.threshold:
            self.reset()
            return []
        self.count += 1
        if self.fired or self.count < self.ticks:
            return []
        self.fired = True
        return [Event(self.modality, self.observation, self.source)]


class GraspFailed(EventSource):
    """Emits Event(modality, observation) when a grasp was commanded and, `ticks` runs later,
    the holding flag still reads false. attempted / holding: graph -> bool."""

    def __init__(self, modality: str, attempted: Callable[[Graph], bool], holding: Callable[[Graph], bool],
                 ticks: int = 1, observation: int = 1, source: str = "") -> None:
        if ticks < 1:
            raise ModelError(f"GraspFailed({modality!r}) needs ticks >= 1")
        self.modality, self.attempted, self.holding, self.ticks = modality, attempted, holding, int(ticks)
        self.observation, self.source = observation, source
        self.count = 0

    def poll(self, graph: Graph) -> list[Event]:
        if not self.attempted(graph) or self.holding(graph):
            self.count = 0
            return []
        self.count += 1
        if self.count != self.ticks:
            return []
        return [Event(self.modality, self.observation, self.source)]
