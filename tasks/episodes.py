"""`make_episode(task, split, index)`: the deterministic episode; `robot_start(episode, seed)`."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from tasks.context import layout_context
from tasks.definitions import TASKS, Draft
from tasks.episode import SPLITS, Episode, EpisodeError, layout_of

MIN_OBJECTS, MAX_OBJECTS = 25, 30


def task_definition(task: str):
    if task not in TASKS:
        raise EpisodeError(f"unknown task {task!r}; choose one of {sorted(TASKS)}")
    return TASKS[task]


@lru_cache(maxsize=256)
def make_episode(task: str, split: str, index: int) -> Episode:
    """Episode `index` of `task` in `split`: its layout, 25-30 objects, targets and stages."""
    definition = task_definition(task)
    macro, micro = layout_of(split, index)
    rng = np.random.default_rng([sorted(TASKS).index(task), sorted(SPLITS).index(split), index, 4242])
    draft = Draft(layout_context(macro, micro, definition.articulation), rng)
    targets, stages = definition.draw(draft)
    draft.fill(int(rng.integers(MIN_OBJECTS, MAX_OBJECTS + 1)))
    return Episode(task=task, split=split, index=index, macro=macro, micro=micro, objects=tuple(draft.objects),
                   targets=tuple(targets), articulation=definition.articulation, stages=stages,
                   max_steps=definition.max_steps)


def robot_start(episode: Episode, seed: int | None) -> tuple[float, float, float]:
    """The base pose (x, y, yaw) the seed picks: a drivable cell of the floor's main region (every
    target's pick and place regions lie in it), a uniform heading."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    rng = np.random.default_rng(seed)
    cells = np.argwhere(context.reach.main)
    cell = cells[int(rng.integers(len(cells)))]
    x, y = context.grid.to_world(cell)
    return float(x), float(y), float(rng.uniform(-np.pi, np.pi))
