"""The declared dynamics of a state: p(s_{t+1} | parents_t, controls_t).

In the filtering graph (one time slice per level) the transition does not send messages inside the
slice: its contribution to the current step is the empirical prior it predicted at the time advance
(see `StatePrior`), so its energy here is 0. The planner rolls it forward over policies; a time-
unrolled graph turns it into one `TransitionStep` per step.
"""
from __future__ import annotations

import numpy as np

from fg_engine.factor import Factor
from fg_engine.discrete.tensors import contract, one_hot
from fg_engine.variables import Categorical, Control


class Transition(Factor):
    """B: (n_target, *parent sizes, *control sizes); every column over axis 0 sums to 1.

    variables = (target, *parents, *controls). The target is usually among its own parents.
    """

    kind = "transition"

    def __init__(self, name: str, target: Categorical, parents: tuple[Categorical, ...],
                 controls: tuple[Control, ...], table: np.ndarray, level: str = "") -> None:
        super().__init__(name, (target, *parents, *controls), level)
        self.target = target
        self.parents = tuple(parents)
        self.controls = tuple(controls)
        self.table = np.asarray(table, dtype=float)

    def energy(self) -> float:
        return 0.0

    def control_distribution(self, control: Control) -> np.ndarray:
        """The action taken if there is one, else the action posterior q(u)."""
        return control.probs if control.value is None else one_hot(control.value, control.size)

    def predict(self, actions: dict[str, int] | None = None) -> np.ndarray:
        """p(s_{t+1}) = sum B(s'| parents, u) prod q(parent) p(u), shape (n_target,).

        actions: control name -> index, overriding the controls' own values.
        """
        actions = actions or {}
        beliefs = [self.target.probs]  # placeholder for the kept axis
        beliefs += [p.probs for p in self.parents]
        beliefs += [one_hot(actions[c.name], c.size) if c.name in actions else self.control_distribution(c)
                    for c in self.controls]
        return contract(self.table, beliefs, keep=0)

    def slice(self, actions: dict[str, int]) -> np.ndarray:
        """B[..., u]: the table over (target, *parents) for the given control values."""
        index = tuple(actions[c.name] for c in self.controls)
        return self.table[(Ellipsis, *index)] if index else self.table
