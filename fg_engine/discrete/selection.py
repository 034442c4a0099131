"""Action selection: from a planner's q(pi) to the first-step action of each control.

Randomness is explicit: a sampled selection holds its own numpy Generator.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from fg_engine.discrete.planner import PolicyPlanner


class ActionSelection(ABC):
    @abstractmethod
    def select(self, planner: PolicyPlanner) -> dict[str, int]:
        """Control name -> action index, from the planner's latest q(pi)."""


class MostProbablePolicy(ActionSelection):
    """The first action of argmax q(pi) (pymdp's deterministic, sampling_mode='full')."""

    def select(self, planner: PolicyPlanner) -> dict[str, int]:
        return planner.first_actions(int(np.argmax(planner.q_pi)))


class SampledPolicy(ActionSelection):
    """A policy drawn from softmax(alpha * ln q(pi)) (pymdp's stochastic, sampling_mode='full')."""

    def __init__(self, rng: np.random.Generator, alpha: float = 1.0) -> None:
        self.rng, self.alpha = rng, float(alpha)

    def select(self, planner: PolicyPlanner) -> dict[str, int]:
        return planner.first_actions(planner.draw(self.rng, self.alpha))


class MostProbableActions(ActionSelection):
    """Each control's argmax of its marginal q(u) (pymdp's deterministic, sampling_mode='marginal')."""

    def select(self, planner: PolicyPlanner) -> dict[str, int]:
        return {c.name: int(np.argmax(planner.action_marginal(i))) for i, c in enumerate(planner.controls)}


def act(selection: ActionSelection | None, planner: PolicyPlanner) -> None:
    """Set each control's value (the action taken) to the selection's choice; None: only plan."""
    if selection is None:
        return
    chosen = selection.select(planner)
    for control in planner.controls:
        control.value = chosen[control.name]
