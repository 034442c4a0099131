"""The one place where an agent's privileged facts are read off the simulator.

`task_facts(env)` turns a reset `TaskEnv` into a `models.agent.facts.TaskFacts`: the floor map,
the drawers' and the fridge door's geometry and joint states, the targets' start and goal centres
and the stage list: what the seed paper's agent was given too (README, "privileged information").
"""
from __future__ import annotations

import mujoco
import numpy as np

from models.agent.facts import (ArticulationFacts, JointKind, StageFacts, StageKind, TargetFacts,
                                TaskFacts)
from tasks.collision_groups import GROUP_STRUCTURE
from tasks.stages import Close, Open, Pick, Place

_STAGE_KIND = {Pick: StageKind.PICK, Place: StageKind.PLACE, Open: StageKind.OPEN, Close: StageKind.CLOSE}


def _horizontal(vector: np.ndarray) -> np.ndarray:
    flat = np.array([vector[0], vector[1], 0.0])
    return flat / np.linalg.norm(flat)


def _articulation(model: mujoco.MjModel, data: mujoco.MjData, art) -> ArticulationFacts:
    joint = model.joint(art.joint).id
    body = model.body(art.body).id
    if art.kind == "drawer":
        kind, front = JointKind.SLIDE, _horizontal(data.xaxis[joint])          # a drawer opens along its axis
    else:                                                                      # the closed door's outer normal
        kind, front = JointKind.HINGE, _horizontal(data.xmat[model.body_parentid[body]].reshape(3, 3)[:, 1])
    return ArticulationFacts(
        name=art.body, kind=kind, axis=data.xaxis[joint].copy(), anchor=data.xanchor[joint].copy(),
        handle=data.site_xpos[model.site(art.handle).id].copy(), front=front,
        q=float(data.qpos[model.jnt_qposadr[joint]]), open_at=art.open_at, closed_at=art.closed_at,
        upper=art.upper)


def _inside(apartment, receptacle: str) -> str | None:
    """The articulated part whose inside holds `receptacle` (a drawer, or the fridge's door)."""
    found = apartment.receptacle(receptacle)
    if found.kind == "drawer":
        return found.furniture
    if found.kind == "fridge":
        return next(a.body for a in apartment.articulations if a.kind == "door")
    return None


def _obstacle_boxes(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Static and articulated box geoms of the scene (walls, furniture, drawers, doors)."""
    boxes = [g for g in range(model.ngeom)
             if model.geom_group[g] == GROUP_STRUCTURE and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
             and model.geom_contype[g] != 0]
    return (data.geom_xpos[boxes].copy(), model.geom_size[boxes].copy(),
            data.geom_xmat[boxes].reshape(-1, 3, 3).copy())


def task_facts(env) -> TaskFacts:
    """Facts of the running episode of `env` (a reset tasks.env.TaskEnv, unwrapped)."""
    env = getattr(env, "unwrapped", env)
    model, data, episode = env.model, env.data, env.episode
    apartment = env.privileged._context.apartment
    targets = tuple(TargetFacts(t.object, t.start, t.goal, t.start_receptacle, t.goal_receptacle,
                                _inside(apartment, t.start_receptacle), _inside(apartment, t.goal_receptacle))
                    for t in episode.targets)
    index = {t.object: k for k, t in enumerate(episode.targets)}
    stages = []
    for stage in episode.stages:
        kind = _STAGE_KIND[type(stage)]
        if kind in (StageKind.PICK, StageKind.PLACE):
            stages.append(StageFacts(stage.name, kind, target=index[stage.object]))
        else:
            stages.append(StageFacts(stage.name, kind, articulation=stage.articulation.body))
    centres, halves, rotations = _obstacle_boxes(model, data)
    return TaskFacts(task=episode.task, floor=env.privileged.floor_grid(), targets=targets,
                     articulations=tuple(_articulation(model, data, a) for a in env.privileged.articulations),
                     stages=tuple(stages), obstacle_centres=centres, obstacle_halves=halves,
                     obstacle_rotations=rotations)
