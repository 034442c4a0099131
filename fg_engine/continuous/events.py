"""Upward events of a continuous level: a goal reached, a goal given up on, a grasp that held or failed.

Every source fires at most once per goal or attempt; `reset()` re-arms it (a controller calls it
whenever a new goal is written, so a new goal close to the old one is reported again).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.events import Event
from fg_engine.graph import Graph
from fg_engine.level import EventSource


class GoalReached(EventSource):
    """Emits Event(modality, observation) once the goal error stays below `threshold` for
    `ticks` consecutive runs of the level; re-arms on `reset` (a new goal is written) and when
    the error rises above the threshold again. error: graph -> float (e.g. end-effector
    distance; inf when there is no goal)."""

    def __init__(self, modality: str, error: Callable[[Graph], float], threshold: float, ticks: int,
                 observation: int = 0, source: str = "") -> None:
        if threshold <= 0 or ticks < 1:
            raise ModelError(f"GoalReached({modality!r}) needs threshold > 0 and ticks >= 1")
        self.modality, self.error, self.threshold, self.ticks = modality, error, float(threshold), int(ticks)
        self.observation, self.source = observation, source
        self.count, self.fired = 0, False

    def modalities(self) -> tuple[str, ...]:
        return (self.modality,)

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

    def reset(self) -> None:
        self.count = 0

    def modalities(self) -> tuple[str, ...]:
        return (self.modality,)

    def poll(self, graph: Graph) -> list[Event]:
        if not self.attempted(graph) or self.holding(graph):
            self.count = 0
            return []
        self.count += 1
        if self.count != self.ticks:
            return []
        return [Event(self.modality, self.observation, self.source)]


class GoalTimeout(EventSource):
    """Emits Event(modality, observation) once per goal when the goal is not reached in time:
    `max_ticks` runs after the goal was set (`reset`) while the error is still >= `threshold`, or
    earlier when the error made no progress: its best value did not fall by at least
    `min_progress` (relative) over the last `stall_ticks` runs. error: graph -> float (inf: no
    goal, never times out). reached: graph -> bool, True once the goal was reached (no timeout
    after that)."""

    def __init__(self, modality: str, error: Callable[[Graph], float], threshold: float, max_ticks: int,
                 stall_ticks: int, min_progress: float = 0.01, observation: int = 0, source: str = "",
                 reached: Callable[[Graph], bool] = lambda graph: False) -> None:
        if threshold <= 0 or max_ticks < 1 or stall_ticks < 1 or not 0 <= min_progress < 1:
            raise ModelError(f"GoalTimeout({modality!r}) needs threshold > 0, max_ticks >= 1, stall_ticks >= 1 "
                             f"and 0 <= min_progress < 1")
        self.modality, self.error, self.threshold = modality, error, float(threshold)
        self.max_ticks, self.stall_ticks, self.min_progress = int(max_ticks), int(stall_ticks), float(min_progress)
        self.observation, self.source, self.reached = observation, source, reached
        self.reset()

    def modalities(self) -> tuple[str, ...]:
        return (self.modality,)

    def reset(self) -> None:
        self.count, self.fired, self.best, self.best_at = 0, False, np.inf, 0

    def poll(self, graph: Graph) -> list[Event]:
        if self.fired:
            return []
        if self.reached(graph):                 # reached once: this goal never times out
            self.fired = True
            return []
        error = self.error(graph)
        if not math.isfinite(error):
            return []
        self.count += 1
        if error < self.threshold:
            self.best, self.best_at = min(self.best, error), self.count
            return []
        if error < self.best * (1.0 - self.min_progress):
            self.best, self.best_at = error, self.count
        if self.count >= self.max_ticks or self.count - self.best_at >= self.stall_ticks:
            self.fired = True
            return [Event(self.modality, self.observation, self.source)]
        return []


class Grasped(EventSource):
    """Emits Event(modality, observation) once per attempt when a commanded grasp holds: the
    holding flag turns true while a grasp is commanded. attempted / holding: graph -> bool."""

    def __init__(self, modality: str, attempted: Callable[[Graph], bool], holding: Callable[[Graph], bool],
                 observation: int = 0, source: str = "") -> None:
        self.modality, self.attempted, self.holding = modality, attempted, holding
        self.observation, self.source = observation, source
        self.fired = False

    def modalities(self) -> tuple[str, ...]:
        return (self.modality,)

    def reset(self) -> None:
        self.fired = False

    def poll(self, graph: Graph) -> list[Event]:
        if not self.attempted(graph):
            self.fired = False
            return []
        if self.fired or not self.holding(graph):
            return []
        self.fired = True
        return [Event(self.modality, self.observation, self.source)]
