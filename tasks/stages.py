"""Stages of a task: each knows its predicate and the target it points the agent at.

A stage reads the world through `WorldState` (tasks.world.SimWorld implements it over MuJoCo).
`done(state)` is the stage's success predicate; `target(state)` -> (start (3,), goal (3,)) is what the
agent is pointed at while the stage is current (the environment's `obj_start` / `obj_goal`).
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
    """Pick `object` (body name); start and goal are the episode's centres (3,) of the object."""

    name: str
    object: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def done(self, state: WorldState) -> bool:
        return predicates.picked(state.held, self.object)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        """(the object's centre now, its goal centre)."""
        return state.position(self.object), np.array(self.goal)


@dataclass(frozen=True)
class Place:
    """Place `object` within predicates.PLACE_RADIUS of `goal` (3,) and let go of it."""

    name: str
    object: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]

    def done(self, state: WorldState) -> bool:
        return predicates.placed(state.position(self.object), np.array(self.goal), state.held, self.object)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        """(the object's centre now, its goal centre)."""
        return state.position(self.object), np.array(self.goal)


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
    """Close the drawer or door `articulation`: its handle now -> its handle when closed (q = 0)."""

    name: str
    articulation: Articulation

    def done(self, state: WorldState) -> bool:
        return predicates.is_closed(state.joint(self.articulation.joint), self.articulation)

    def target(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        art = self.articulation
        return state.handle_at(art.body, state.joint(art.joint)), state.handle_at(art.body, 0.0)


Stage = Pick | Place | Open | Close
FINAL = (Place, Close)      # stage kinds whose predicates must still hold when the task ends
