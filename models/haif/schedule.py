"""How a controller level is updated each tick: the fused plan, or the general rules near obstacles.

Per tick: GaussNewtonFlow (`iterations` linearly implicit predictive-coding steps of size
`step`), then ActionFlow on the action variables; or both fused into one compiled plan
(models.haif.compiled), the default. Obstacle repulsors are declared from the start; the level
checks once per tick, with one batched query along the arm's segments, whether any obstacle is
within `obstacle_range` (at least the repulsors' range gamma). When none is, every repulsor is
inactive and the fused plan (which leaves them out) is exact; when one is, the level runs on the
general rules with the smaller step `obstacle_step` (the repulsors' 1/d^4 curvature makes long
steps overshoot). The range is wider than gamma so that the arm is already on the slower
general flow when it enters the repulsors' range: on the simulated Fetch driving past a sphere
(tests/robots/test_whole_body_obstacle.py) a range of 0.3 or 0.6 m let a segment into the sphere,
1.0 m did not. `obstacle_range=inf` runs the general rules whenever the port holds any obstacle.
Cost: the general rules take about 10 ms a whole-body tick against about 0.13 ms fused
(examples/benchmarks/haif_step.py), so a scene with obstacles near the arm is slow until the
lowering covers the repulsors.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fg_engine.graph import Graph
from fg_engine.level import Level, UpdateRule
from fg_engine.variables import Gaussian, Variable
from fg_engine.continuous import Action, ActionFlow, GaussNewtonFlow
from models.haif.compiled import CompiledFlow, Done
from models.haif.obstacle_force import ObstaclePort, SegmentRepulsor
from models.kinematics import KinematicChain


@dataclass(frozen=True)
class FlowParams:
    """Schedule of the level: gradient steps per tick and their size."""

    iterations: int = 2
    step: float = 100.0           # h of the implicit flow (large: each step lands near the flow's fixed point)
    limit_margin: float = 2e-4    # rad kept between a joint and its limit by the action box
    fused: bool = True            # run the level as one compiled plan (models.haif.compiled) away from obstacles
    obstacle_step: float = 1.0    # h while an obstacle is within range
    obstacle_range: float = 1.0   # m: the general rules run while an obstacle is this close to an arm segment

    def install(self, level: Level, order: list, port: ObstaclePort, segment_points: list, **plan) -> None:
        """Set `level`'s rules. order: the Gaussian beliefs in chain order (the fused plan's slots);
        segment_points: the pose beliefs whose consecutive positions span the arm's segments;
        plan: CompiledFlow's extras (drive, to_root)."""
        far = (CompiledFlow(order, self.step, self.iterations, vanishing=(SegmentRepulsor,), **plan) if self.fused
               else GaussNewtonFlow(step=self.step, iterations=self.iterations))
        near = GaussNewtonFlow(step=self.obstacle_step, iterations=self.iterations)
        level.rules[Gaussian] = ObstacleSwitch(port, segment_points, self.obstacle_range, far, near)
        level.rules[Action] = Done()


def joint_velocity_box(chain: KinematicChain, speed: np.ndarray, margin: float, dt: float):
    """angles (n,) -> (low, high) joint velocity commands (n,) within +-speed that keep every joint
    `margin` inside its limits after one control period dt (never forcing a joint already outside)."""
    lower, upper = chain.lower + margin, chain.upper - margin

    def box(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        low = np.maximum(-speed, np.minimum((lower - angles) / dt, 0.0))
        high = np.minimum(speed, np.maximum((upper - angles) / dt, 0.0))
        return low, high
    return box


class ObstacleSwitch(UpdateRule):
    """The Gaussian family's rule: `far` (fused plan or general flow) while no obstacle is within
    `reach` (m) of the arm's segments, else `near` (general flow); the action flow follows on the
    general paths (the fused plan updates the actions itself)."""

    def __init__(self, port: ObstaclePort, points: list, reach: float, far: UpdateRule, near: UpdateRule,
                 samples: int = 9) -> None:
        self.port, self.points, self.reach, self.far, self.near = port, list(points), float(reach), far, near
        self.fractions = np.linspace(0.0, 1.0, samples)[:, None]
        self.action_flow = ActionFlow()
        self.last_near = False            # which path the last tick took (for reports and tests)

    def obstacle_in_range(self) -> bool:
        if self.port.empty:
            return False
        ends = np.array([p.mean[0, :3] for p in self.points])                       # (k, 3)
        samples = ends[:-1, None, :] + self.fractions[None] * (ends[1:] - ends[:-1])[:, None, :]
        distance, _ = self.port.nearest(samples.reshape(-1, 3))
        return bool(np.min(distance) < self.reach)

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        self.last_near = self.obstacle_in_range()
        rule = self.near if self.last_near else self.far
        rule.sweep(graph, level, variables)
        if not isinstance(rule, CompiledFlow):
            actions = graph.cached(("actions", level.name),
                                   lambda: [v for v in graph.level_variables(level.name) if isinstance(v, Action)])
            self.action_flow.sweep(graph, level, actions)
