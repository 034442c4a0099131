"""Levels: sub-models of the one graph, each with its own clock, rules and event sources."""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from fg_engine.clocks import Clock, EveryStep
from fg_engine.events import Event

if TYPE_CHECKING:
    from fg_engine.graph import Graph
    from fg_engine.scheduler import UpdateRule


class EventSource(ABC):
    """Something that looks at a level after it runs and reports outcomes upward."""

    @abstractmethod
    def poll(self, graph: "Graph") -> list[Event]:
        """Events this level emits now (possibly none)."""


@dataclass(eq=False)
class Level:
    """A named sub-model. `parent` is the level above it (None for a top level).

    rules: per-variable-type update rules that override the scheduler's registry on this level
    (e.g. a pymdp-compatible parallel fixed-point schedule instead of coordinate ascent).
    """

    name: str
    clock: Clock = field(default_factory=EveryStep)
    parent: str | None = None
    rules: dict[type, "UpdateRule"] = field(default_factory=dict)
    event_sources: list[EventSource] = field(default_factory=list)
