"""Privileged information: what the simulator knows and a real robot would not.

Named as such on purpose: an agent that reads `PrivilegedInfo` is not solving the benchmark from
its sensors. The oracle, the validators and ablations ("with a perfect map") use it.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from models.occupancy import OccupancyGrid
from tasks.context import layout_context
from tasks.episode_spec import Episode
from tasks.furniture.parts import Articulation
from tasks.surfaces import Surface, read_surfaces


@dataclass(frozen=True)
class ObjectPose:
    """A free object's pose: centre of mass `pos` (3,), world frame; orientation `quat` (4,) w-x-y-z."""

    pos: np.ndarray
    quat: np.ndarray


@dataclass(frozen=True)
class JointState:
    """An articulated part now: its joint position `q` (m or rad), open / closed predicates."""

    articulation: Articulation
    q: float

    @property
    def is_open(self) -> bool:
        return self.q >= self.articulation.open_at

    @property
    def is_closed(self) -> bool:
        return self.q <= self.articulation.closed_at


class PrivilegedInfo:
    """Read-only privileged views of the running scene of `episode` (model, data of the environment)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, episode: Episode) -> None:
        self.model, self.data, self.episode = model, data, episode
        self._context = layout_context(episode.macro, episode.micro, episode.articulation)

    def floor_grid(self) -> OccupancyGrid:
        """The floor OccupancyGrid at 0.05 m of walls, furniture and articulated parts in the episode's
        initial articulation (not inflated; no robot, no objects)."""
        return self._context.grid

    def traversable(self) -> np.ndarray:
        """Bool (ny, nx) over floor_grid(): cells the 0.3 m base can reach from the start region."""
        return self._context.reach.main

    @property
    def articulations(self) -> tuple[Articulation, ...]:
        return self._context.apartment.articulations

    def joint_states(self) -> dict[str, JointState]:
        """Per articulated body (drawer_k, fridge_door): its joint position now."""
        out = {}
        for art in self.articulations:
            q = float(self.data.qpos[self.model.joint(art.joint).qposadr[0]])
            out[art.body] = JointState(art, q)
        return out

    def receptacle_poses(self) -> dict[str, Surface]:
        """Per receptacle, its surface (centre, frame, half extents, clearance) in its current pose
        (a drawer's inside moves with the drawer)."""
        return read_surfaces(self.model, self.data, self._context.apartment.receptacles)

    def object_poses(self) -> dict[str, ObjectPose]:
        """Per free object of the episode, its current centre of mass and orientation."""
        out = {}
        for spec in self.episode.objects:
            body = self.model.body(spec.name).id
            out[spec.name] = ObjectPose(self.data.xipos[body].copy(), self.data.xquat[body].copy())
        return out
