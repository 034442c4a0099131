"""Event sources of discrete levels: what a level reports upward after it runs."""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from fg_engine.events import Event
from fg_engine.graph import Graph
from fg_engine.level import EventSource
from fg_engine.discrete.tensors import log_stable
from fg_engine.variables import Categorical


class WhenBelief(EventSource):
    """Emits `make_event(graph)` when q(variable in `states`) reaches `threshold`.

    It fires once on entering that region of belief and re-arms when the belief drops below again,
    so a level that stays at its goal reports it once.
    """

    def __init__(self, variable: Categorical, states: Sequence[str], threshold: float,
                 make_event: Callable[[Graph], Event | None]) -> None:
        self.variable = variable
        self.indices = [variable.index(s) for s in states]
        self.threshold = float(threshold)
        self.make_event = make_event
        self.armed = True

    def poll(self, graph: Graph) -> list[Event]:
        mass = float(self.variable.probs[self.indices].sum())
        if mass < self.threshold:
            self.armed = True
            return []
        if not self.armed:
            return []
        self.armed = False
        event = self.make_event(graph)
        return [] if event is None else [event]


class ReportPosterior(EventSource):
    """Sends the level's posterior over `variable` up as a log-likelihood vector for `modality`
    (the modality's outcomes above are this variable's states)."""

    def __init__(self, variable: Categorical, modality: str) -> None:
        self.variable, self.modality = variable, modality

    def poll(self, graph: Graph) -> list[Event]:
        return [Event(self.modality, log_stable(np.asarray(self.variable.probs)), source=self.variable.level)]
