"""Time advance of a filtering level: what happens between two ticks of a discrete level.

Before inferring the new step: every prior that was not set fresh from outside becomes the
prediction of its transition from the previous posterior and the action taken (a state without
transition keeps its posterior), and observations used by the previous tick are forgotten.
After inferring: priors and data are marked used.
"""
from __future__ import annotations

from fg_engine.graph import Graph
from fg_engine.level import Level
from fg_engine.discrete.factors import StatePrior
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.transition import Transition


class TimeAdvance:
    def begin(self, graph: Graph, level: Level) -> None:
        priors, transitions, likelihoods = level_parts(graph, level)
        # Predict every prior from the old posteriors before installing any of them.
        predictions = []
        for prior in priors:
            if prior.fresh:
                continue
            transition = transitions.get(id(prior.variable))
            predicted = transition.predict() if transition is not None else prior.variable.probs.copy()
            predictions.append((prior, predicted))
        for prior, predicted in predictions:
            prior.advance_to(predicted)
        for likelihood in likelihoods:
            if likelihood.stale:
                likelihood.clear()

    def end(self, graph: Graph, level: Level) -> None:
        priors, _, likelihoods = level_parts(graph, level)
        for prior in priors:
            prior.fresh = False
        for likelihood in likelihoods:
            if likelihood.has_datum:
                likelihood.stale = True


def level_parts(graph: Graph, level: Level) -> tuple[list[StatePrior], dict[int, Transition], list[Likelihood]]:
    def build():
        factors = graph.level_factors(level.name)
        return ([f for f in factors if isinstance(f, StatePrior)],
                {id(f.target): f for f in factors if isinstance(f, Transition)},
                [f for f in factors if isinstance(f, Likelihood)])
    return graph.cached(("discrete_parts", level.name), build)
