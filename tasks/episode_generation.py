"""`make_episode(task, split, index)`: the deterministic episode; `robot_start(episode, seed)`."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from tasks.context import layout_context
from tasks.definitions import TASKS, Draft
from tasks.episode_spec import SPLITS, Episode, EpisodeError, layout_of
from tasks.start_pose import pose_is_clear

MIN_OBJECTS, MAX_OBJECTS = 25, 30
START_TRIES = 1000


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
    """The base pose (x, y, yaw) the seed picks for `episode`: uniform over the cells of the floor's
    main drivable region (every target's pick and place regions lie in it) and headings, redrawn
    until the Fetch with its arm at rest is clear of every obstacle (tasks.start_pose).
    seed None draws a fresh start each call; an int gives the same start every time."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    key = [sorted(TASKS).index(episode.task), sorted(SPLITS).index(episode.split), episode.index]
    rng = np.random.default_rng(None if seed is None else [int(seed), *key, 9173])
    cells = np.argwhere(context.reach.main)
    for _ in range(START_TRIES):
        x, y = context.grid.to_world(cells[int(rng.integers(len(cells)))])
        yaw = float(rng.uniform(-np.pi, np.pi))
        if pose_is_clear(context.reach, float(x), float(y), yaw):
            return float(x), float(y), yaw
    raise EpisodeError(f"no clear start pose for {episode.task} {episode.split} #{episode.index} "
                       f"in {START_TRIES} draws (seed {seed})")
