"""Episodes as plain data, and the splits (by floor plan: train 0-2, val 3, test 4)."""
from __future__ import annotations

from dataclasses import dataclass

from tasks.apartment.plans import N_MICRO
from tasks.stages import Stage

SPLITS: dict[str, tuple[int, ...]] = {"train": (0, 1, 2), "val": (3,), "test": (4,)}


class EpisodeError(ValueError):
    """An unknown task or split, or a bad episode index."""


@dataclass(frozen=True)
class ObjectSpec:
    """A free object: body `name` of YCB `kind` resting on `receptacle`, centre `pos`, yaw."""

    name: str
    kind: str
    receptacle: str
    pos: tuple[float, float, float]
    yaw: float


@dataclass(frozen=True)
class Target:
    """An object to move: its start and goal centres and the receptacles they lie on."""

    object: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    start_receptacle: str
    goal_receptacle: str


@dataclass(frozen=True)
class Episode:
    """Everything `(task, split, index)` fixes. articulation: initial joint positions that differ
    from 0 (all drawers and the fridge closed otherwise). The robot's start is not here: the seed
    picks it (tasks.episode_generation.robot_start)."""

    task: str
    split: str
    index: int
    macro: int
    micro: int
    objects: tuple[ObjectSpec, ...]
    targets: tuple[Target, ...]
    articulation: tuple[tuple[str, float], ...]
    stages: tuple[Stage, ...]
    max_steps: int

    def object(self, name: str) -> ObjectSpec:
        for spec in self.objects:
            if spec.name == name:
                return spec
        raise KeyError(f"episode has no object named {name!r}")


def check_split(split: str) -> tuple[int, ...]:
    if split not in SPLITS:
        raise EpisodeError(f"unknown split {split!r}; choose one of {sorted(SPLITS)}")
    return SPLITS[split]


def layout_of(split: str, index: int) -> tuple[int, int]:
    """(macro, micro) of episode `index` of `split`: the split's layouts in turn."""
    macros = check_split(split)
    if not isinstance(index, int) or isinstance(index, bool) or index < 0:
        raise EpisodeError(f"episode index must be a non-negative int, got {index!r}")
    slot = index % (len(macros) * N_MICRO)
    return macros[slot // N_MICRO], slot % N_MICRO
