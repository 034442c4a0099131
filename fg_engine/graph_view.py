"""What the graph's protocols (update rules, event sources, links) may read of the graph.

`fg_engine.graph.Graph` implements it. The protocols are declared against this view, not against
the graph, so that they sit below the graph in the import order (the graph holds them, the
scheduler above calls them).
"""
from __future__ import annotations

from typing import Any, Callable, Protocol

from fg_engine.factor import Factor
from fg_engine.variables import Variable


class GraphView(Protocol):
    name: str
    variables: dict[str, Variable]
    factors: dict[str, Factor]
    version: int

    def variable(self, name: str) -> Variable: ...

    def neighbours(self, variable: Variable) -> list[Factor]: ...

    def level_variables(self, level: str) -> list[Variable]: ...

    def level_factors(self, level: str) -> list[Factor]: ...

    def cached(self, key: tuple, build: Callable[[], Any]) -> Any: ...

    def observe(self, port: str, value: Any) -> None: ...
