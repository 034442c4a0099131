"""How a controller level is updated each tick: GaussNewtonFlow, then ActionFlow, fused by default.

Per tick: GaussNewtonFlow (`iterations` linearly implicit predictive-coding steps of size
`step`), then ActionFlow on the action variables. By default both run as fused plans: the
controller's factor kinds are lowered (models.haif.lowerings, added to the scheduler's registry)
into the same Gauss-Newton system, any factor without a lowering linearising itself beside them
(fg_engine.continuous.fused_flow); `fused=False` keeps the general rules (the reference the fused
plan is tested against), and so does a scheduler whose registry is empty (`Lowerings()`).
Obstacle repulsors are declared from the start; the level checks once per tick, with one batched
query along the arm's segments, whether any obstacle is within `obstacle_range` (at least the
repulsors' range gamma). While one is, the flow takes the smaller step `obstacle_step` (the
repulsors' 1/d^4 curvature makes long steps overshoot). The range is wider than gamma so that
the arm already takes the smaller steps when it enters the repulsors' range: on the simulated
Fetch driving past a sphere (tests/robots/test_whole_body_obstacle.py) a range of 0.3 or 0.6 m
let a segment into the sphere, 1.0 m did not. `obstacle_range=inf` takes the smaller step
whenever the port holds any obstacle.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.variables import Gaussian, Variable
from fg_engine.continuous import Action, ActionFlow, GaussNewtonFlow
from fg_engine.fast_call import FastCall
from fg_engine.continuous.layout import LevelLayout
from models.haif.lowerings import haif_lowerings
from models.haif.obstacle_force import ObstaclePort, SegmentRepulsor
from models.haif.obstacle_queries import along_segments, boxes_within, segment_samples, spheres_within
from models.obstacles import BoxObstacles, SphereObstacles


@dataclass(frozen=True)
class FlowParams:
    """Schedule of the level: gradient steps per tick and their size."""

    iterations: int = 2
    step: float = 100.0           # h of the implicit flow (large: each step lands near the flow's fixed point)
    limit_margin: float = 2e-4    # rad kept between a joint and its limit by the action box
    fused: bool = True            # lower the level's factors into fused plans (models.haif.lowerings)
    obstacle_step: float = 1.0    # h while an obstacle is within range
    obstacle_range: float = 1.0   # m: the general rules run while an obstacle is this close to an arm segment

    def install(self, level: Level, port: ObstaclePort, segment_points: list, **_) -> None:
        """Set `level`'s rules. segment_points: the pose beliefs whose consecutive positions span
        the arm's segments."""
        far = GaussNewtonFlow(step=self.step, iterations=self.iterations)
        near = GaussNewtonFlow(step=self.obstacle_step, iterations=self.iterations)
        level.rules[Gaussian] = ObstacleSwitch(port, segment_points, self.obstacle_range, far, near, fused=self.fused)
        level.rules[Action] = LevelActionFlow(fused=self.fused)


def _with_haif(lowerings, fused: bool):
    """The scheduler's registry plus the controller's kinds; None: stay general (fused=False, or
    an empty registry: the scheduler's all-general reference)."""
    if not fused or lowerings.empty:
        return None
    return lowerings.merged(haif_lowerings())


class LevelActionFlow(ActionFlow):
    """ActionFlow, lowered with the controller's kinds added (see `_with_haif`)."""

    def __init__(self, fused: bool = True) -> None:
        super().__init__()
        self.fused = fused

    def lowered(self, graph, level, variables, lowerings) -> UpdateRule:
        merged = _with_haif(lowerings, self.fused)
        return self if merged is None else super().lowered(graph, level, variables, merged)


class ObstacleSwitch(UpdateRule):
    """The Gaussian family's rule: `far` while no obstacle is within `reach` (m) of the arm's
    segments, else `near` (the same flow with a smaller step); each lowered to a fused plan."""

    def __init__(self, port: ObstaclePort, points: list, reach: float, far: UpdateRule, near: UpdateRule,
                 samples: int = 9, fused: bool = True) -> None:
        self.port, self.points, self.reach, self.far, self.near = port, list(points), float(reach), far, near
        self.samples, self.fused = samples, fused
        self.fractions = np.linspace(0.0, 1.0, samples)
        self.last_near = False            # which path the last tick took (for reports and tests)
        self.layout: LevelLayout | None = None     # lowered: the segments' ends read from its X
        self._ends = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self._spheres_within, self._boxes_within = FastCall(spheres_within), FastCall(boxes_within)

    def lowered(self, graph, level, variables, lowerings) -> UpdateRule:
        merged = _with_haif(lowerings, self.fused)
        if merged is None:
            return self
        switch = ObstacleSwitch(self.port, self.points, self.reach, self.far.lowered(graph, level, variables, merged),
                                self.near.lowered(graph, level, variables, merged), self.samples, fused=True)
        layout = LevelLayout.of_level(graph, level)
        if all(map(layout.holds, self.points)):
            offsets = np.array([layout.offset(p) for p in self.points], np.int64)
            switch.layout, switch._ends = layout, (offsets[:-1].copy(), offsets[1:].copy())
        return switch

    def compiled_kernels(self) -> tuple:
        return self.far.compiled_kernels() + self.near.compiled_kernels()

    def obstacle_in_range(self) -> bool:
        if self.port.empty:
            return False
        if self.layout is None:
            points = along_segments(self.points, self.fractions)
        else:                             # the same samples, compiled, from the level's current X
            self.layout.check()
            query = self.port.query
            if type(query) is SphereObstacles:                    # the same answer in one kernel call
                return self._spheres_within(self.layout.X, *self._ends, self.fractions, query.centres, query.radii,
                                            self.reach)
            if type(query) is BoxObstacles:
                return self._boxes_within(self.layout.X, *self._ends, self.fractions, query.centres, query.halves,
                                          query.rotations, self.reach)
            points = segment_samples(self.layout.X, *self._ends, self.fractions)
        distance, _ = self.port.nearest(points)
        return bool(np.min(distance) < self.reach)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        near = self.obstacle_in_range()
        if self.last_near and not near:
            self._release(graph, level)
        self.last_near = near
        (self.near if near else self.far).sweep(graph, level, variables)

    def _release(self, graph: Graph, level: Level) -> None:
        """Leaving the short step: the far plan has no repulsor on (nothing is within reach), so
        the port's segment repulsors are let go too; otherwise they keep the near plan's last
        push and every energy read from the factors counts it (SetTable, link dynamics 1.5e5
        while driving)."""
        for factor in graph.level_factors(level.name):
            for force, *_ in getattr(factor, "forces", ()):
                if isinstance(force, SegmentRepulsor) and force.obstacles is self.port:
                    force.release()
