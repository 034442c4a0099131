"""Event sources of discrete levels: what a level reports upward after it runs."""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from fg_engine.events import Event
from fg_engine.graph_view import GraphView
from fg_engine.level import EventSource
from fg_engine.discrete.tensors import log_stable
from fg_engine.variables import Categorical


class WhenBelief(EventSource):
    """Emits `event` when q(variable in `states`) reaches `threshold`.

    It fires once on entering that region of belief and re-arms when the belief drops below again,
    so a level that stays at its goal reports it once. event: the Event to send (its modality is
    checked when the source is attached), or a function graph -> Event | None built at firing
    time (its modality cannot be checked in advance).
    """

    def __init__(self, variable: Categorical, states: Sequence[str], threshold: float,
                 event: Event | Callable[[GraphView], Event | None]) -> None:
        self.variable = variable
        self.indices = [variable.index(s) for s in states]
        self.threshold = float(threshold)
        self.event = event
        self.armed = True

    def modalities(self) -> tuple[str, ...]:
        return (self.event.modality,) if isinstance(self.event, Event) else ()

    def poll(self, graph: GraphView) -> list[Event]:
        mass = float(self.variable.probs[self.indices].sum())
        if mass < self.threshold:
            self.armed = True
            return []
        if not self.armed:
            return []
        self.armed = False
        event = self.event if isinstance(self.event, Event) else self.event(graph)
        return [] if event is None else [event]


class ReportPosterior(EventSource):
    """Sends the level's posterior over `variable` up as a log-likelihood vector for `modality`
    (the modality's outcomes above are this variable's states)."""

    def __init__(self, variable: Categorical, modality: str) -> None:
        self.variable, self.modality = variable, modality

    def modalities(self) -> tuple[str, ...]:
        return (self.modality,)

    def poll(self, graph: GraphView) -> list[Event]:
        return [Event(self.modality, log_stable(np.asarray(self.variable.probs)), source=self.variable.level)]
