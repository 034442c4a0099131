"""pymdp 1.0 itself, run on a `RandomPomdp` (the oracle of the agreement tests and sweep).

Needs the `test` extra (inferactively-pymdp, JAX). JAX is switched to float64 on import. The
whole cycle (infer_states, infer_policies, deterministic sample_action, update_empirical_prior) is
one `equinox.filter_jit` function, so models of one `Structure` compile once.
"""
from __future__ import annotations

import numpy as np

import jax

jax.config.update("jax_enable_x64", True)

import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from pymdp.agent import Agent  # noqa: E402

from fg_engine.interop.random_models import RandomPomdp  # noqa: E402


def make_agent(model: RandomPomdp, num_iter: int = 16, **options) -> Agent:
    """pymdp's Agent for the model (batch axis added); options: further Agent arguments."""
    s = model.structure
    batch = lambda xs: [jnp.asarray(x)[None] for x in xs]  # noqa: E731
    return Agent(A=batch(model.A), B=batch(model.B), C=batch(model.C), D=batch(model.D),
                 E=jnp.asarray(model.E)[None], A_dependencies=[list(d) for d in s.A_dependencies],
                 B_dependencies=[list(d) for d in s.B_dependencies], num_controls=list(s.num_controls),
                 policy_len=s.policy_len, gamma=model.gamma, num_iter=num_iter, **options)


def observation(obs: list[int]) -> list:
    return [jnp.array([[o]]) for o in obs]


@eqx.filter_jit
def cycle(agent: Agent, obs: list, prior: list) -> tuple:
    """One jitted pymdp step; returns (qs, q_pi, neg_efe, action, next prior)."""
    qs = agent.infer_states(obs, prior)
    q_pi, neg_efe = agent.infer_policies(qs)
    action = agent.sample_action(q_pi)
    return qs, q_pi, neg_efe, action, agent.update_empirical_prior(action, qs)


def run(model: RandomPomdp, num_iter: int = 16, **options) -> list[dict]:
    """Per step of model.observations: qs (per factor), q_pi, neg_efe, action, as numpy."""
    agent = make_agent(model, num_iter, **options)
    prior = agent.D
    out = []
    for obs in model.observations:
        qs, q_pi, neg_efe, action, prior = cycle(agent, observation(obs), prior)
        out.append(dict(qs=[np.asarray(q)[0, -1] for q in qs], q_pi=np.asarray(q_pi)[0],
                        neg_efe=np.asarray(neg_efe)[0], action=np.asarray(action)[0]))
    return out
