"""Top-down links into the controller's level (DESIGN.md section 9, on fg_engine's link mechanism).

`link_ee_goal` declares, in the controller's graph, the Bayesian model average of end-effector
goals mu* = sum_k q(u=k) mu*_k from a categorical (a discrete level's skill or approach control)
to the controller's end-effector attractor (fg_engine.continuous.GoalAverage). The controller
must have been declared in the graph that holds the categorical (`ArmController(..., graph=,
parent=)`), so that one scheduler ticks the discrete level first and then the controller.
"""
from __future__ import annotations

import numpy as np

from fg_engine.errors import ShapeError
from fg_engine.variables import Categorical
from fg_engine.continuous import GoalAverage


def link_ee_goal(controller, source: Categorical, targets: np.ndarray, gain: float | None = None,
                 name: str | None = None) -> GoalAverage:
    """targets: (k, 3) world positions, row k the goal that state k of `source` stands for.

    gain: the attractor's gain under every state (the controller's `flow.ee_gain` when None), so
    the goal is active as soon as the source level has run.
    """
    targets = np.asarray(targets, float)
    if targets.shape != (source.size, 3):
        raise ShapeError(f"ee goal link from {source.name!r}: targets must be ({source.size}, 3), got {targets.shape}")
    attractor = controller.arm.ee_goal
    setpoints = np.zeros((source.size, attractor.output_dim))
    setpoints[:, :3] = targets                                  # the quaternion components are masked out
    gains = np.full(source.size, controller.flow.ee_gain if gain is None else float(gain))
    link = GoalAverage(name or f"{source.name}->{controller.arm.prefix}.ee_goal", source, attractor,
                       controller.LEVEL, setpoints, gains)
    return controller.graph.add_link(link)
