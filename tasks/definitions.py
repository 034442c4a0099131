"""The three tasks: which objects become targets, where their goals go, the stage list, the step
budget and the initial articulation (HAB_REFERENCE.md)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.context import LayoutContext
from tasks.episode_spec import ObjectSpec, Target
from tasks.sampling import SurfaceSampler
from tasks.stages import Close, Open, Pick, Place, Stage
from tasks.ycb import KINDS, ObjectKind, kind

FRIDGE_OPEN = 2.356
MAX_TRIES = 200


class DraftError(RuntimeError):
    """An episode whose objects could not be placed (a layout with too little free surface)."""


class Draft:
    """An episode being drawn: the objects placed so far and the surfaces they took."""

    def __init__(self, context: LayoutContext, rng: np.random.Generator) -> None:
        self.context, self.rng = context, rng
        self.sampler = SurfaceSampler(context, rng)
        self.objects: list[ObjectSpec] = []

    def receptacles(self, kind_of_receptacle: str) -> list[str]:
        return [r.name for r in self.context.apartment.receptacles if r.kind == kind_of_receptacle]

    def random_kind(self) -> ObjectKind:
        return KINDS[str(self.rng.choice(sorted(KINDS)))]

    def add(self, kind_: ObjectKind, receptacle: str) -> ObjectSpec | None:
        point = self.sampler.sample(receptacle, kind_)
        if point is None:
            return None
        spec = ObjectSpec(f"obj_{len(self.objects)}", kind_.name, receptacle, tuple(map(float, point)),
                          float(self.rng.uniform(-np.pi, np.pi)))
        self.objects.append(spec)
        return spec

    def target(self, kind_: ObjectKind, start: str, goal: str) -> Target | None:
        """Place a new object on `start` with a free goal on `goal`; when the goal does not fit
        the object stays as a distractor and None is returned."""
        spec = self.add(kind_, start)
        if spec is None:
            return None
        goal_point = self.sampler.sample(goal, kind_)
        if goal_point is None:
            return None
        return Target(spec.name, spec.pos, tuple(map(float, goal_point)), start, goal)

    def targets(self, wanted: int, pick) -> list[Target]:
        """Draw `wanted` targets; pick() -> (kind, start receptacle, goal receptacle)."""
        found = []
        for _ in range(MAX_TRIES):
            if len(found) == wanted:
                return found
            target = self.target(*pick())
            if target is not None:
                found.append(target)
        raise DraftError(f"placed only {len(found)} of {wanted} targets")

    def fill(self, total: int) -> None:
        """Add distractors on any receptacle they fit until `total` objects are placed."""
        names = sorted(self.context.surfaces)
        for _ in range(MAX_TRIES * 4):
            if len(self.objects) >= total:
                return
            self.add(self.random_kind(), str(self.rng.choice(names)))
        raise DraftError(f"placed only {len(self.objects)} of {total} objects")


def _pick_place(targets: list[Target]) -> tuple[Stage, ...]:
    stages: list[Stage] = []
    for k, t in enumerate(targets, start=1):
        stages += [Pick(f"pick_{k}", t.object, t.start, t.goal), Place(f"place_{k}", t.object, t.start, t.goal)]
    return tuple(stages)


@dataclass(frozen=True)
class TidyHouse:
    name: str = "TidyHouse"
    max_steps: int = 5000
    articulation: tuple[tuple[str, float], ...] = ()

    def draw(self, draft: Draft) -> tuple[list[Target], tuple[Stage, ...]]:
        """5 objects from open surfaces to goals on other open surfaces."""
        surfaces = draft.receptacles("open")

        def pick():
            start, goal = draft.rng.choice(surfaces, size=2, replace=False)
            return draft.random_kind(), str(start), str(goal)

        targets = draft.targets(5, pick)
        return targets, _pick_place(targets)


@dataclass(frozen=True)
class PrepareGroceries:
    name: str = "PrepareGroceries"
    max_steps: int = 4000
    articulation: tuple[tuple[str, float], ...] = (("fridge_door_hinge", FRIDGE_OPEN),)

    def draw(self, draft: Draft) -> tuple[list[Target], tuple[Stage, ...]]:
        """Fridge open: 2 objects fridge shelf -> counter, then 1 counter -> fridge shelf."""
        counters = ["counter_left", "counter_right"]
        out_of_fridge = draft.targets(2, lambda: (draft.random_kind(), "fridge_shelf", str(draft.rng.choice(counters))))
        into_fridge = draft.targets(1, lambda: (draft.random_kind(), str(draft.rng.choice(counters)), "fridge_shelf"))
        targets = out_of_fridge + into_fridge
        return targets, _pick_place(targets)


@dataclass(frozen=True)
class SetTable:
    name: str = "SetTable"
    max_steps: int = 4500
    articulation: tuple[tuple[str, float], ...] = ()

    def draw(self, draft: Draft) -> tuple[list[Target], tuple[Stage, ...]]:
        """Bowl: a closed drawer -> a table; apple: the closed fridge -> the same table."""
        apartment = draft.context.apartment
        table = str(draft.rng.choice(["table_0", "table_1"]))
        drawers = [a.body for a in apartment.articulations if a.kind == "drawer"]
        bowl = draft.targets(1, lambda: (kind("024_bowl"), f"{draft.rng.choice(drawers)}_inside", table))[0]
        apple = draft.targets(1, lambda: (kind("013_apple"), "fridge_shelf", table))[0]
        drawer = apartment.articulation(apartment.receptacle(bowl.start_receptacle).furniture)
        fridge = apartment.articulation("fridge_door")
        stages = (Open("open_drawer", drawer), Pick("pick_bowl", bowl.object, bowl.start, bowl.goal),
                  Place("place_bowl", bowl.object, bowl.start, bowl.goal), Close("close_drawer", drawer),
                  Open("open_fridge", fridge), Pick("pick_apple", apple.object, apple.start, apple.goal),
                  Place("place_apple", apple.object, apple.start, apple.goal), Close("close_fridge", fridge))
        return [bowl, apple], stages


TASKS = {task.name: task for task in (TidyHouse(), PrepareGroceries(), SetTable())}
