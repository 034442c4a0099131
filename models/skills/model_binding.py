"""Declaring into a given graph: every `declare_*` of the agent's discrete levels takes a DSL
`Model` or a bare `fg_engine.Graph` (e.g. the graph a controller was declared into)."""
from __future__ import annotations

from fg_engine import Graph, Model


def as_model(model_or_graph: Model | Graph) -> Model:
    """The Model itself, or a Model that declares into the given Graph."""
    if isinstance(model_or_graph, Model):
        return model_or_graph
    if isinstance(model_or_graph, Graph):
        model = Model(model_or_graph.name)
        model.graph = model_or_graph
        return model
    raise TypeError(f"expected a fg_engine Model or Graph, got {type(model_or_graph).__name__}")
