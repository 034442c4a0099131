"""The `map` level of the agent's graph: a Gaussian-mixture map fed by RGB-D camera ports.

`declare_map(graph, ...)` adds the level on its own clock (every `every` control steps), one
`GaussianMixtureMap` variable, one port per camera (default `head_camera` and `arm_camera`, each
taking a `CameraFrame` or world points (n, 6)) and the streaming CAVI rule on that level. Points
the `exclude` predicate marks (the robot's own links, the held object) and pixels a frame's own
`exclude` mask marks are left out before the map sees them. The handles answer the obstacle
protocol (`obstacles()`) and project the floor grid (`floor()`); `due(step)` says when to render.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from fg_engine.clocks import EveryN
from fg_engine.errors import ModelError
from fg_engine.exponential import GaussianMixtureMap, MixturePrior, PointCloudObservation, StreamingCAVI
from fg_engine.exponential.evidence import as_points
from fg_engine.graph import Graph
from models.occupancy import OccupancyGrid
from models.vbgs.camera import CameraFrame
from models.vbgs.ellipsoids import EllipsoidObstacles
from models.vbgs.floor import floor_grid

#: the map's default prior: components start as 0.05 m blobs (cells are 0.05 m)
DEFAULT_PRIOR = MixturePrior(covariance=np.eye(3) * 0.05 ** 2)

#: points (n, 6) -> bool (n,), True for points to leave out
PointFilter = Callable[[np.ndarray], np.ndarray]


class CameraPort(PointCloudObservation):
    """A camera's port: takes a `CameraFrame` (or world points (n, 6)) and keeps the points that
    `exclude` does not mark."""

    def __init__(self, name: str, mixture: GaussianMixtureMap, port: str, exclude: PointFilter | None = None) -> None:
        super().__init__(name, mixture, port)
        self.exclude = exclude

    def to_points(self, value: Any) -> np.ndarray:
        points = value.points() if isinstance(value, CameraFrame) else value
        points = as_points(points, self.port)
        if self.exclude is not None and len(points):
            drop = np.asarray(self.exclude(points), dtype=bool)
            if drop.shape != (len(points),):
                raise ModelError(f"port {self.port!r}: the exclude predicate returned shape {drop.shape}, "
                                 f"expected ({len(points)},)")
            points = points[~drop]
        return points


@dataclass(frozen=True, eq=False)
class MapHandles:
    """level: its name; mixture: the map variable; ports: the camera port names; rule: its CAVI rule."""

    level: str
    mixture: GaussianMixtureMap
    ports: tuple[str, ...]
    rule: StreamingCAVI
    clock: EveryN

    def due(self, step: int) -> bool:
        """Whether the map level runs at control step `step` (render the cameras only then)."""
        return self.clock.due(step, False)

    def obstacles(self, factor: float = 2.0, min_count: float = 5.0) -> EllipsoidObstacles:
        """The obstacle query over the components with at least `min_count` points."""
        return EllipsoidObstacles.from_mixture(self.mixture.plug_in(), factor, min_count)

    def floor(self, origin: tuple[float, float], shape: tuple[int, int], resolution: float = 0.05,
              band: tuple[float, float] = (0.05, 1.5), factor: float = 2.0, min_count: float = 5.0) -> OccupancyGrid:
        """The map projected onto the floor (see models.vbgs.floor)."""
        return floor_grid(self.mixture.plug_in(), origin, shape, resolution, band, factor, min_count)


def declare_map(graph: Graph, level: str = "map", *, every: int = 15, parent: str | None = None,
                cameras: Sequence[str] = ("head_camera", "arm_camera"), prefix: str = "",
                components: int = 4000, prior: MixturePrior | None = None, seed: int | np.random.Generator = 0,
                rule: StreamingCAVI | None = None, exclude: PointFilter | None = None) -> MapHandles:
    """Declare the map level. Ports are named `prefix + camera`; the map variable `level + ".mixture"`.
    Defaults: K = 4000 components with a prior component standard deviation of 0.05 m (a scripted
    look-around of an apartment uses about 2700 to 3200 of them; examples/vbgs_survey.py)."""
    if not cameras:
        raise ModelError(f"map level {level!r} needs at least one camera port")
    clock = EveryN(every)
    lv = graph.add_level(level, clock=clock, parent=parent)
    mixture = graph.add_variable(GaussianMixtureMap(f"{level}.mixture", level=level, components=components,
                                                    prior=prior or DEFAULT_PRIOR, seed=seed))
    ports = tuple(f"{prefix}{camera}" for camera in cameras)
    for port in ports:
        graph.add_factor(CameraPort(f"{level}.{port}.points", mixture, port, exclude))
    rule = rule or StreamingCAVI()
    lv.rules[GaussianMixtureMap] = rule
    return MapHandles(level, mixture, ports, rule, clock)
