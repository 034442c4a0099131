"""Stages of a task: each knows its predicate and the target it points the agent at.

A stage reads the world through `WorldState` (the environment's simulator adapter implements it).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from tasks import predicates
from tasks.furniture.parts import Articulation


class WorldState(Protocol):
    held: str | None

    def position(self, body: str) -> np.ndarray:
        """Centre of mass (3,) of a body, world frame."""
        ...

    def joint(self, name: str) -> float:
        ...

    def handle_at(self, body: str, q: float) -> np.ndarray:
        """World position (3,) the handle of articulated `body` would have at joint position q."""
        ...


@dataclass(frozen=True)
class Pick:
    name: str
    object: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def done(self, state: WorldState) -> bool:
        return predicates.picked(state.held, self.object)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.start), np.array(self.goal)


@dataclass(frozen=True)
class Place:
    name: str
    object: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def done(self, state: WorldState) -> bool:
        return predicates.placed(state.position(self.object), np.array(self.goal), state.held, self.object)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.start), np.array(self.goal)


@dataclass(frozen=True)
class Open:
    """Open the drawer or door `articulation`: its handle now -> its handle when open."""

    name: str
    articulation: Articulation

    def done(self, state: WorldState) -> bool:
        return predicates.is_open(state.joint(self.articulation.joint), self.articulation)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        art = self.articulation
        q = state.joint(art.joint)
        return state.handle_at(art.body, q), state.handle_at(art.body, max(q, (art.open_at + art.upper) / 2))


@dataclass(frozen=True)
class Close:
    name: str
    articulation: Articulation

    def done(self, state: WorldState) -> bool:
        return predicates.is_closed(state.joint(self.articulation.joint), self.articulation)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        art = self.articulation
        return state.handle_at(art.body, state.joint(art.joint)), state.handle_at(art.body, 0.0)


Stage = Pick | Place | Open | Close
