"""A scripted look-around that builds the perception map from the Fetch's head camera.

In each room of the episode's layout the base is placed (teleported) at `stands` traversable points
along the room's long axis and turned through `turns` headings; at each heading the head camera's
RGB-D frame becomes world points, the robot's own points are left out (inside the bounding sphere,
plus a margin, of one of its geoms), and the map level absorbs the frame. Used by
examples/vbgs_survey.py (IoU against the true floor grid) and `aif map` (pictures).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import mujoco
import numpy as np

from fg_engine.exponential import MixturePrior
from fg_engine.graph import Graph
from fg_engine.scheduler import Scheduler
from models.occupancy import OccupancyGrid
from models.vbgs import MapHandles, declare_map
from tasks.context import LayoutContext


def robot_points(model: mujoco.MjModel, data: mujoco.MjData, margin: float = 0.05) -> Callable[[np.ndarray], np.ndarray]:
    """Predicate (points (n, 6) -> bool (n,)): inside the bounding sphere + margin of a robot geom
    (the geoms under `base_link`), at the geoms' current poses."""
    geoms = np.flatnonzero(model.body_rootid[model.geom_bodyid] == model.body("base_link").id)
    radii = model.geom_rbound[geoms] + margin

    def inside(points: np.ndarray) -> np.ndarray:
        offsets = points[:, None, :3] - data.geom_xpos[geoms][None]
        return (np.einsum("nki,nki->nk", offsets, offsets) < radii[None] ** 2).any(axis=1)
    return inside


def stand_points(context: LayoutContext, stands: int) -> list[np.ndarray]:
    """Per room, `stands` points (2,) along its long axis: the reachable cell centres nearest to them."""
    centres = context.grid.to_world(np.argwhere(context.reach.main))
    points = []
    for room in context.layout.plan.rooms.values():
        inside = (centres[:, 0] > room.x0) & (centres[:, 0] < room.x1) & (centres[:, 1] > room.y0) & (centres[:, 1] < room.y1)
        if not inside.any():
            continue
        long_x = (room.x1 - room.x0) >= (room.y1 - room.y0)
        for fraction in (np.arange(stands) + 0.5) / stands:
            goal = (np.array([room.x0 + fraction * (room.x1 - room.x0), 0.5 * (room.y0 + room.y1)]) if long_x else
                    np.array([0.5 * (room.x0 + room.x1), room.y0 + fraction * (room.y1 - room.y0)]))
            points.append(centres[inside][np.argmin(np.linalg.norm(centres[inside] - goal, axis=1))])
    return points


def floor_mask(grid: OccupancyGrid, size: tuple[float, float]) -> np.ndarray:
    """Cells whose centres lie inside the floor plan's rectangle [0, width] x [0, height]."""
    centres = grid.to_world(np.stack(np.indices(grid.shape), axis=-1))
    return (centres[..., 0] > 0) & (centres[..., 0] < size[0]) & (centres[..., 1] > 0) & (centres[..., 1] < size[1])


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """|a and b| / |a or b| of two boolean arrays (1 when both are empty)."""
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0


@dataclass
class LookAround:
    """stands, turns: the script; components, sigma: the map (K, prior component standard deviation
    in metres); robot_margin: metres around the robot's geoms left out."""

    stands: int = 3
    turns: int = 12
    components: int = 4000
    sigma: float = 0.05
    robot_margin: float = 0.05
    seed: int = 0
    path: list[np.ndarray] = field(default_factory=list)

    def run(self, env, context: LayoutContext, after_frame: Callable[[int, MapHandles], None] | None = None) -> MapHandles:
        """Look around in `env` (a reset tasks.env.TaskEnv); `after_frame(frame_index, handles)` after each frame."""
        graph = Graph("look_around")
        handles = declare_map(graph, every=1, cameras=("head_camera",), components=self.components, seed=self.seed,
                              prior=MixturePrior(covariance=np.eye(3) * self.sigma ** 2),
                              exclude=robot_points(env.model, env.data, self.robot_margin))
        scheduler = Scheduler(graph)
        frame = 0
        for xy in stand_points(context, self.stands):
            self.path.append(xy)
            for yaw in np.linspace(-np.pi, np.pi, self.turns, endpoint=False):
                env.control.place_base(float(xy[0]), float(xy[1]), float(yaw))
                graph.observe("head_camera", env.robot.point_cloud("head_camera"))
                scheduler.step()
                if after_frame is not None:
                    after_frame(frame, handles)
                frame += 1
        return handles
