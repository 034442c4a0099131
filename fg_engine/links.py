"""Links between levels: a level's beliefs become priors (or goals) of another level.

A link reads its `source` level and writes its `target` level; the scheduler calls `propagate`
each time the source level has run. Links point down the hierarchy, so they may not form a cycle.
"""
from __future__ import annotations

from abc import ABC, abstractmethod

from fg_engine.graph_view import GraphView


class Link(ABC):
    def __init__(self, name: str, source: str, target: str) -> None:
        self.name, self.source, self.target = name, source, target

    @abstractmethod
    def propagate(self, graph: GraphView) -> None:
        """Write the target level's prior from the source level's current beliefs."""

    def reads(self) -> str | None:
        """The graph node whose belief this link reads, for exporters; None: its source level."""
        return None

    def writes(self) -> str | None:
        """The graph node this link writes, for exporters; None: its target level."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}: {self.source} -> {self.target})"
