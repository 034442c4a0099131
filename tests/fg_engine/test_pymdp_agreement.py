"""Agreement with pymdp 1.0 (the oracle, float64) on random models with sparse dependencies.

Six fixed structures (1 to 3 factors, 1 to 3 modalities, policy_len 1 to 3, up to 729 policies),
nine random models each, two steps each: state posteriors, q_pi and neg_efe within 1e-5, and the
same deterministic action. Structures are fixed so that JAX compiles six times; the 50+ random
structure sweep is examples/pymdp_sweep.py.
"""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine.interop import reference
from fg_engine.interop.pymdp import from_arrays
from pymdp_cases import MODELS_PER_STRUCTURE, STRUCTURES, assert_step_agrees, models


def run_facade(model) -> list[dict]:
    agent = from_arrays(**model.arrays())
    out = []
    for obs in model.observations:
        qs = agent.infer_states(obs)
        q_pi, neg_efe = agent.infer_policies()
        action = agent.sample_action()
        agent.update_empirical_prior(action)
        out.append(dict(qs=qs, q_pi=q_pi, neg_efe=neg_efe, action=action))
    return out


@pytest.mark.parametrize("index", range(len(STRUCTURES)))
def test_facade_matches_pymdp(index: int) -> None:
    structure = STRUCTURES[index]
    for model in models(structure, seed=100 + index):
        theirs = reference.run(model)
        ours = run_facade(model)
        for step_ours, step_theirs in zip(ours, theirs, strict=True):
            assert_step_agrees(step_ours, step_theirs)
            np.testing.assert_array_equal(step_ours["action"], step_theirs["action"])


def test_sweep_covers_the_required_ranges() -> None:
    assert len(STRUCTURES) * MODELS_PER_STRUCTURE >= 50
    assert {len(s.num_states) for s in STRUCTURES} == {1, 2, 3}
    assert {len(s.num_obs) for s in STRUCTURES} == {1, 2, 3}
    assert {s.policy_len for s in STRUCTURES} == {1, 2, 3}
    assert max(s.num_policies for s in STRUCTURES) <= 1000
    assert any(len(d) < len(s.num_states) for s in STRUCTURES for d in s.A_dependencies)


def test_policy_order_is_construct_policies() -> None:
    from pymdp.control import construct_policies

    structure = STRUCTURES[4]
    agent = from_arrays(**models(structure, seed=1)[0].arrays())
    theirs = np.asarray(construct_policies(list(structure.num_states), list(structure.num_controls),
                                           structure.policy_len))
    np.testing.assert_array_equal(agent.policies, theirs)


@pytest.mark.parametrize("switches", [dict(use_utility=False), dict(use_states_info_gain=False)])
def test_efe_switches_match_pymdp(switches: dict) -> None:
    for model in models(STRUCTURES[1], seed=7)[:3]:
        theirs = reference.run(model, **switches)
        agent = from_arrays(**model.arrays(), **switches)
        for obs, ref in zip(model.observations, theirs, strict=True):
            qs = agent.infer_states(obs)
            q_pi, neg_efe = agent.infer_policies()
            assert_step_agrees(dict(qs=qs, q_pi=q_pi, neg_efe=neg_efe), ref)
            agent.update_empirical_prior(agent.sample_action())


def test_action_marginals_match_pymdp_get_marginals() -> None:
    import jax.numpy as jnp
    from pymdp.control import get_marginals

    structure = STRUCTURES[4]
    model = models(structure, seed=3)[0]
    agent = from_arrays(**model.arrays())
    agent.infer_states(model.observations[0])
    q_pi, _ = agent.infer_policies()
    theirs = get_marginals(jnp.asarray(q_pi), jnp.asarray(agent.policies), list(structure.num_controls))
    for control, marginal in zip(agent.controls, theirs, strict=True):
        np.testing.assert_allclose(control.probs, np.asarray(marginal), rtol=0, atol=1e-12)
