"""The privileged facts the agent is given at an episode's start, as plain numpy data.

These are exactly what the seed paper's agent was also given: the floor map, the articulated parts'
geometry and joint states (hinge or slide axis, anchor, handle), the targets' start and goal centres,
and the task's stage list. Everything else the agent learns from its observation dict. The simulator
side (tasks/agent_facts.py) builds a `TaskFacts` in one place and hands it over in `reset`'s `info`
under the key "facts".

Positions are world-frame metres; joint positions are metres (drawers) or radians (doors).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from models import quaternion as quat
from models.occupancy import OccupancyGrid


class FactsError(ValueError):
    """A malformed fact (wrong shape, unknown name)."""


class JointKind(Enum):
    SLIDE = "drawer"        # q in metres along `axis`
    HINGE = "door"          # q in radians about `axis` through `anchor`


class StageKind(Enum):
    PICK = "pick"
    PLACE = "place"
    OPEN = "open"
    CLOSE = "close"


def _vector(value, size: int, what: str) -> np.ndarray:
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise FactsError(f"{what} must be {size} finite numbers, got {value!r}")
    return array


@dataclass(frozen=True)
class ArticulationFacts:
    """A drawer or the fridge door at the episode's start.

    axis (3,): unit joint axis; anchor (3,): a point on it; handle (3,): the handle at joint position
    q; front (3,): horizontal unit normal of the front the handle is on, pointing into the room, at
    q = 0 (closed); open_at / closed_at: the benchmark's predicate thresholds; upper: joint range
    [0, upper].
    """

    name: str
    kind: JointKind
    axis: np.ndarray
    anchor: np.ndarray
    handle: np.ndarray
    front: np.ndarray
    q: float
    open_at: float
    closed_at: float
    upper: float

    def __post_init__(self) -> None:
        for field_name in ("axis", "anchor", "handle", "front"):
            object.__setattr__(self, field_name, _vector(getattr(self, field_name), 3, f"{self.name}.{field_name}"))
        if not isinstance(self.kind, JointKind):
            raise FactsError(f"{self.name}.kind must be a JointKind, got {self.kind!r}")
        norm = np.linalg.norm(self.axis)
        if norm < 1e-9:
            raise FactsError(f"{self.name}.axis must not be zero")
        object.__setattr__(self, "axis", self.axis / norm)

    def handle_at(self, q: float) -> np.ndarray:
        """Handle position (3,) when the joint is at q."""
        delta = float(q) - self.q
        if self.kind is JointKind.SLIDE:
            return self.handle + delta * self.axis
        return self.anchor + quat.rotate(quat.from_axis_angle(self.axis, delta), self.handle - self.anchor)

    def joint_at(self, handle: np.ndarray) -> float:
        """The joint position at which the handle is nearest `handle` (3,) (the inverse of
        handle_at): the offset along the slide, or the angle about the hinge's axis."""
        seen = np.asarray(handle, float).reshape(3) - self.anchor
        if self.kind is JointKind.SLIDE:
            return self.q + float(np.dot(seen - (self.handle - self.anchor), self.axis))
        here = self.handle - self.anchor
        here, seen = here - np.dot(here, self.axis) * self.axis, seen - np.dot(seen, self.axis) * self.axis
        return self.q + float(np.arctan2(np.dot(self.axis, np.cross(here, seen)), np.dot(here, seen)))

    def front_at(self, q: float) -> np.ndarray:
        """Horizontal unit normal (3,) of the handle's front when the joint is at q."""
        if self.kind is JointKind.SLIDE:
            return self.front
        turned = quat.rotate(quat.from_axis_angle(self.axis, float(q)), self.front)
        turned[2] = 0.0
        return turned / np.linalg.norm(turned)


@dataclass(frozen=True)
class TargetFacts:
    """An object to move: start and goal centres (3,), the receptacles they lie on, and the
    articulated part whose inside holds each (None on an open surface)."""

    object: str
    start: np.ndarray
    goal: np.ndarray
    start_receptacle: str
    goal_receptacle: str
    start_inside: str | None = None
    goal_inside: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vector(self.start, 3, f"{self.object}.start"))
        object.__setattr__(self, "goal", _vector(self.goal, 3, f"{self.object}.goal"))


@dataclass(frozen=True)
class StageFacts:
    """One stage of the benchmark's ordered list: its name, kind and what it acts on (a target index
    for pick / place, an articulation name for open / close)."""

    name: str
    kind: StageKind
    target: int | None = None
    articulation: str | None = None


@dataclass(frozen=True)
class TaskFacts:
    """Everything privileged an agent receives at `reset`.

    obstacle_boxes: static scene geometry near which the arm must not pass, as oriented boxes:
    centres (n, 3), half extents (n, 3), rotations (n, 3, 3) (world from box frame). PRIVILEGED
    beyond the seed paper's list (it had the 2-D floor map only): read by models.skills.stands to
    choose stands where the folded arm clears the furniture.
    """

    task: str
    floor: OccupancyGrid
    targets: tuple[TargetFacts, ...]
    articulations: tuple[ArticulationFacts, ...]
    stages: tuple[StageFacts, ...]
    obstacle_centres: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle_halves: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle_rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)))

    def __post_init__(self) -> None:
        names = {a.name for a in self.articulations}
        for stage in self.stages:
            if stage.target is not None and not 0 <= stage.target < len(self.targets):
                raise FactsError(f"stage {stage.name!r} points at target {stage.target}, "
                                 f"but there are {len(self.targets)} targets")
            if stage.articulation is not None and stage.articulation not in names:
                raise FactsError(f"stage {stage.name!r} names unknown articulation {stage.articulation!r}")
        for target in self.targets:
            for inside in (target.start_inside, target.goal_inside):
                if inside is not None and inside not in names:
                    raise FactsError(f"target {target.object!r} lies inside unknown articulation {inside!r}")
        n = len(self.obstacle_centres)
        if np.shape(self.obstacle_halves) != (n, 3) or np.shape(self.obstacle_rotations) != (n, 3, 3):
            raise FactsError("obstacle boxes need centres (n, 3), halves (n, 3) and rotations (n, 3, 3)")

    def articulation(self, name: str) -> ArticulationFacts:
        for art in self.articulations:
            if art.name == name:
                return art
        raise FactsError(f"no articulation named {name!r}; have {[a.name for a in self.articulations]}")
