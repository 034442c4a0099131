"""Levels: sub-models of the one graph, each with its own clock, rules and event sources.

This module also declares the two protocols a level holds, below the graph in the import order:
`UpdateRule` (how a family of variables is updated in a tick) and `EventSource` (what a level
reports upward after it runs). Both read the graph through `GraphView`.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

from fg_engine.clocks import Clock, EveryStep
from fg_engine.events import Event
from fg_engine.graph_view import GraphView
from fg_engine.variables import Variable


class EventSource(ABC):
    """Something that looks at a level after it runs and reports outcomes upward."""

    @abstractmethod
    def poll(self, graph: GraphView) -> list[Event]:
        """Events this level emits now (possibly none)."""

    def modalities(self) -> tuple[str, ...]:
        """Every modality this source may emit, checked against the graph's ports and declared
        sinks when the source is attached (`Graph.add_event_source`); () for a source that cannot
        say in advance (then nothing is checked: declare them wherever the source can)."""
        return ()


class UpdateRule(ABC):
    """How one family of variables on a level is updated in one tick."""

    @abstractmethod
    def sweep(self, graph: GraphView, level: "Level", variables: list[Variable]) -> None:
        """Update `variables` (all of this rule's family on `level`) in place."""

    def lowered(self, graph: GraphView, level: "Level", variables: list[Variable], lowerings) -> "UpdateRule":
        """The rule that runs in this one's place on `level`: a fused plan of the same updates for
        the factors `lowerings` (a `fg_engine.lowering.Lowerings`) can lower, the general updates
        for the others. The scheduler asks once per graph version. Default: this rule itself."""
        return self

    def compiled_kernels(self) -> tuple:
        """The numba kernels this rule's sweep calls: the scheduler compiles them together when it
        plans (fg_engine.precompile, for those with a prototype). Default: none."""
        return ()


@dataclass(eq=False)
class Level:
    """A named sub-model. `parent` is the level above it (None for a top level).

    rules: per-variable-type update rules that override the scheduler's registry on this level
    (e.g. a pymdp-compatible parallel fixed-point schedule instead of coordinate ascent).
    kernels: compiled kernels (fg_engine.compiled.kernel) that the level's declaration calls
    outside its rules (its event sources, the observation binding of its ports): `Scheduler.plan`
    compiles them with the plan's own.
    """

    name: str
    clock: Clock = field(default_factory=EveryStep)
    parent: str | None = None
    rules: dict[type, UpdateRule] = field(default_factory=dict)
    event_sources: list[EventSource] = field(default_factory=list)
    kernels: list = field(default_factory=list)
