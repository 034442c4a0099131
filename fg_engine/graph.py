"""The graph: one container for every variable, factor, level and link of the generative model.

`to_networkx()` gives the bipartite networkx graph (variables on one side, factors on the other)
that the exporters draw; `hierarchy()` the levels' networkx digraph. networkx is imported only
there: the level order is `fg_engine.level_order`'s.
"""
from __future__ import annotations

from collections import defaultdict
from graphlib import CycleError
from typing import TYPE_CHECKING, Any, Iterable

from fg_engine.clocks import Clock, EveryStep
from fg_engine.errors import (CyclicHierarchyError, DuplicateNameError, ModelError, UnknownModalityError,
                              UnknownNameError)
from fg_engine.factor import Factor
from fg_engine.level import EventSource, Level
from fg_engine.level_order import top_down
from fg_engine.links import Link
from fg_engine.observation import Observed
from fg_engine.variables import Variable

if TYPE_CHECKING:
    import networkx as nx


class Graph:
    """Keyed variables and factors, grouped into levels, joined by links."""

    def __init__(self, name: str = "model") -> None:
        self.name = name
        self.variables: dict[str, Variable] = {}
        self.factors: dict[str, Factor] = {}
        self.levels: dict[str, Level] = {}
        self.links: list[Link] = []
        self._neighbours: dict[str, list[Factor]] = defaultdict(list)
        self._ports: dict[str, list[Factor]] = defaultdict(list)
        #: modalities whose events leave the graph (returned by Scheduler.step to its caller)
        self._sinks: list[str] = []
        #: bumped by every declaration; structural queries are cached against it (a tick must not
        #: rebuild the hierarchy or rescan every node)
        self.version = 0
        self._cache: dict[tuple, Any] = {}

    # --- declaration -------------------------------------------------------------------------
    def add_level(self, name: str, clock: Clock | None = None, parent: str | None = None) -> Level:
        if name in self.levels:
            raise DuplicateNameError(f"level {name!r} is declared twice")
        if parent is not None and parent not in self.levels:
            raise UnknownNameError(f"level {name!r} names parent {parent!r}, which is not a declared level")
        level = Level(name, clock or EveryStep(), parent)
        self.levels[name] = level
        self.version += 1
        return level

    def level(self, name: str) -> Level:
        try:
            return self.levels[name]
        except KeyError:
            raise UnknownNameError(f"no level named {name!r}; levels are {sorted(self.levels)}") from None

    def add_variable(self, variable: Variable) -> Variable:
        self._check_new_name(variable.name, "variable")
        self.level(variable.level)
        self.variables[variable.name] = variable
        self.version += 1
        return variable

    def add_factor(self, factor: Factor) -> Factor:
        self._check_new_name(factor.name, "factor")
        self.level(factor.level)
        for variable in factor.variables:
            if self.variables.get(variable.name) is not variable:
                raise UnknownNameError(f"factor {factor.name!r} refers to variable {variable.name!r}, "
                                       "which is not declared in this graph")
        self.factors[factor.name] = factor
        for variable in dict.fromkeys(factor.variables):
            self._neighbours[variable.name].append(factor)
        if isinstance(factor, Observed):
            self._ports[factor.port].append(factor)
        self.version += 1
        return factor

    def add_link(self, link: Link) -> Link:
        for end in (link.source, link.target):
            self.level(end)
        if any(existing.name == link.name for existing in self.links):
            raise DuplicateNameError(f"link {link.name!r} is declared twice")
        try:                                 # a link from a level to itself is a cycle too
            top_down(list(self.levels), self._hierarchy_edges() + [(link.source, link.target)])
        except CycleError:
            raise CyclicHierarchyError(f"link {link.name!r} from {link.source!r} to {link.target!r} "
                                       "would make the level hierarchy cyclic") from None
        self.links.append(link)
        self.version += 1
        return link

    def declare_sink(self, modality: str) -> None:
        """Events of `modality` are for the scheduler's caller (e.g. an agent above a controller's
        own graph): `Scheduler.step` returns them and nothing inside the graph receives them."""
        if not isinstance(modality, str) or not modality:
            raise ModelError(f"a sink needs a non-empty string modality, got {modality!r}")
        if modality not in self._sinks:
            self._sinks.append(modality)
            self.version += 1

    def add_event_source(self, level: str, source: EventSource, *, to_caller: bool = False) -> EventSource:
        """Attach `source` to `level`. Each modality it emits must be an observation port of this
        graph or a declared sink; `to_caller=True` declares its modalities as sinks first."""
        target = self.level(level)
        if not isinstance(source, EventSource):
            raise ModelError(f"level {level!r}: {source!r} is not an EventSource")
        if to_caller:
            for modality in source.modalities():
                self.declare_sink(modality)
        for modality in source.modalities():
            if modality not in self._ports and modality not in self._sinks:
                raise UnknownModalityError(
                    f"event source {type(source).__name__} on level {level!r} emits modality {modality!r}, "
                    f"which is no observation port of graph {self.name!r} (ports {sorted(self._ports)}) and no "
                    f"declared sink (sinks {self._sinks}); declare the likelihood first or pass to_caller=True")
        target.event_sources.append(source)
        self.version += 1
        return source

    def _check_new_name(self, name: str, what: str) -> None:
        if not isinstance(name, str) or not name:
            raise ModelError(f"a {what} needs a non-empty string name, got {name!r}")
        if name in self.variables or name in self.factors:
            raise DuplicateNameError(f"{what} name {name!r} is already used in graph {self.name!r}")

    # --- queries -----------------------------------------------------------------------------
    def variable(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise UnknownNameError(f"no variable named {name!r} in graph {self.name!r}") from None

    def neighbours(self, variable: Variable) -> list[Factor]:
        """Factors that touch `variable`, in declaration order."""
        return self._neighbours[variable.name]

    def cached(self, key: tuple, build: Any) -> Any:
        """`build()` memoised until the next declaration (for rules and exporters that scan the graph)."""
        entry = self._cache.get(key)
        if entry is None or entry[0] != self.version:
            entry = (self.version, build())
            self._cache[key] = entry
        return entry[1]

    def level_variables(self, level: str) -> list[Variable]:
        return self.cached(("level_variables", level),
                           lambda: [v for v in self.variables.values() if v.level == level])

    def level_factors(self, level: str) -> list[Factor]:
        return self.cached(("level_factors", level),
                           lambda: [f for f in self.factors.values() if f.level == level])

    def _hierarchy_edges(self) -> list[tuple[str, str]]:
        """(upper, lower) for each level's parent and each link."""
        return ([(level.parent, level.name) for level in self.levels.values() if level.parent is not None]
                + [(link.source, link.target) for link in self.links])

    def hierarchy(self) -> "nx.DiGraph":
        """Levels as nodes; an edge from each upper level to each level it parents or links down to."""
        import networkx as nx            # for exporters and users: the scheduler does not need it

        hierarchy = nx.DiGraph()
        hierarchy.add_nodes_from(self.levels)
        hierarchy.add_edges_from(self._hierarchy_edges())
        return hierarchy

    def levels_top_down(self) -> list[Level]:
        """Levels in topological order, upper levels first (declaration order breaks ties)."""
        def build() -> list[Level]:
            return [self.levels[name] for name in top_down(list(self.levels), self._hierarchy_edges())]
        return self.cached(("levels_top_down",), build)

    def ports(self) -> list[str]:
        return list(self._ports)

    def port_factors(self, port: str) -> list[Factor]:
        """The observation factors bound to `port` (empty for an unknown port)."""
        return list(self._ports.get(port, ()))

    def sinks(self) -> list[str]:
        return list(self._sinks)

    # --- data and free energy ----------------------------------------------------------------
    def observe(self, port: str, value: Any) -> None:
        """Feed a datum to every observation factor bound to `port`."""
        if port not in self._ports:
            raise UnknownNameError(f"no observation port {port!r} in graph {self.name!r}; "
                                   f"ports are {sorted(self._ports)}")
        for factor in self._ports[port]:
            factor.observe(value)

    def port_level(self, port: str) -> str:
        return self._ports[port][0].level if port in self._ports else ""

    def free_energy(self, level: str | None = None) -> float:
        """F = sum of factor energies + sum of variable negative entropies (one level or all)."""
        factors: Iterable[Factor] = self.factors.values() if level is None else self.level_factors(level)
        variables: Iterable[Variable] = self.variables.values() if level is None else self.level_variables(level)
        return float(sum(f.energy() for f in factors) + sum(v.neg_entropy() for v in variables))

    def to_networkx(self) -> "nx.Graph":
        """Bipartite graph: variable nodes (bipartite=0) and factor nodes (bipartite=1), with their
        level, type and kind as attributes."""
        import networkx as nx

        g = nx.Graph(name=self.name)
        for v in self.variables.values():
            g.add_node(v.name, bipartite=0, level=v.level, type=type(v).__name__, kind="variable")
        for f in self.factors.values():
            g.add_node(f.name, bipartite=1, level=f.level, type=type(f).__name__, kind=f.kind)
            for v in dict.fromkeys(f.variables):
                g.add_edge(f.name, v.name)
        return g
