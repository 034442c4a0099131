"""Sequence inference over a horizon: VMP on the time-unrolled graph of a discrete level.

`unroll(graph, level, observations, actions)` builds a new graph with one copy `name@t` of each
state per step t = 0..T-1: the level's current prior D at t = 0, a `TransitionStep` with the
action taken at t-1 (B[..., u_{t-1}]) for t >= 1, and each modality's likelihood at every step
that has a datum. `infer_sequence` runs mean-field coordinate ascent on it (each q(s_t) gets
messages from its observation, from q(s_{t-1}) forwards and from q(s_{t+1}) backwards) and returns
the smoothed marginals and the free energy of the whole sequence.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from fg_engine.errors import ModelError, ShapeError
from fg_engine.graph import Graph
from fg_engine.discrete.factors import StatePrior, TransitionStep
from fg_engine.discrete.inference import CoordinateAscent
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.time_advance import level_parts
from fg_engine.variables import Categorical, Control

LEVEL = "sequence"


def at(name: str, t: int) -> str:
    return f"{name}@{t}"


def unroll(graph: Graph, level: str, observations: Sequence[dict[str, Any]],
           actions: Sequence[dict[str, int]]) -> Graph:
    """observations[t]: port -> datum at step t (missing ports: no datum); actions[t]: control
    name -> index taken between t and t+1 (len(observations) - 1 entries)."""
    horizon = len(observations)
    if horizon < 1 or len(actions) != horizon - 1:
        raise ShapeError(f"sequence of level {level!r}: {horizon} observation steps need {max(horizon - 1, 0)} "
                         f"actions, got {len(actions)}")
    priors, transitions, likelihoods = level_parts(graph, graph.level(level))
    states = [v for v in graph.level_variables(level) if isinstance(v, Categorical) and not isinstance(v, Control)]
    ports = {lk.port for lk in likelihoods}
    for t, obs in enumerate(observations):
        unknown = set(obs) - ports
        if unknown:
            raise ModelError(f"sequence of level {level!r}: step {t} observes unknown ports {sorted(unknown)}")
    out = Graph(f"{graph.name}:{level}x{horizon}")
    out.add_level(LEVEL)
    copies = {(s.name, t): out.add_variable(Categorical(at(s.name, t), states=s.states, level=LEVEL))
              for t in range(horizon) for s in states}
    for prior in priors:
        out.add_factor(StatePrior(at(prior.name, 0), copies[(prior.variable.name, 0)], prior.probs, LEVEL))
    for t in range(1, horizon):
        for transition in transitions.values():
            names = {c.name for c in transition.controls} - set(actions[t - 1])
            if names:
                raise ModelError(f"sequence of level {level!r}: no action for {sorted(names)} at step {t - 1}")
            parents = tuple(copies[(p.name, t - 1)] for p in transition.parents)
            out.add_factor(TransitionStep(at(transition.name, t), copies[(transition.target.name, t)], parents,
                                          transition.slice(actions[t - 1]), LEVEL))
        for s in states:  # a state without transition persists: identity
            if id(s) not in transitions:
                out.add_factor(TransitionStep(at(f"B[{s.name}]", t), copies[(s.name, t)], (copies[(s.name, t - 1)],),
                                              np.eye(s.size), LEVEL))
    for t, obs in enumerate(observations):
        for lk in likelihoods:
            if lk.port in obs:
                factor = Likelihood(at(lk.name, t), at(lk.port, t), tuple(copies[(v.name, t)] for v in lk.variables),
                                    lk.table, lk.outcomes, LEVEL)
                out.add_factor(factor)
                factor.observe(obs[lk.port])
    return out


@dataclass
class SequencePosterior:
    """marginals[t][state name] -> q(s_t), (n,); free_energy of the whole sequence; the graph."""

    marginals: list[dict[str, np.ndarray]]
    free_energy: float
    graph: Graph
    sweeps: int


def infer_sequence(graph: Graph, level: str, observations: Sequence[dict[str, Any]],
                   actions: Sequence[dict[str, int]], max_sweeps: int = 200, tol: float = 1e-12) -> SequencePosterior:
    """Smoothed mean-field posteriors over the horizon (see the module docstring)."""
    unrolled = unroll(graph, level, observations, actions)
    rule = CoordinateAscent(max_sweeps=max_sweeps, tol=tol, time=None)
    rule.sweep(unrolled, unrolled.level(LEVEL), unrolled.level_variables(LEVEL))
    names = [v.name for v in graph.level_variables(level) if isinstance(v, Categorical) and not isinstance(v, Control)]
    marginals = [{n: unrolled.variables[at(n, t)].probs.copy() for n in names} for t in range(len(observations))]
    return SequencePosterior(marginals, unrolled.free_energy(LEVEL), unrolled, rule.sweeps_run)
