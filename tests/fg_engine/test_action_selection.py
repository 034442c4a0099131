"""Action selection from q(pi): deterministic, sampled with an explicit Generator, marginal."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine import Model
from fg_engine.errors import ModelError, NormalisationError, ShapeError
from fg_engine.discrete.tensors import log_stable, softmax
from fg_engine.discrete.policies import count_policies, enumerate_policies
from fg_engine.discrete.selection import MostProbableActions, MostProbablePolicy, SampledPolicy


def planner_with(q_pi: np.ndarray, sizes=(2, 3)):
    m = Model("sel")
    with m.level("l"):
        s = m.categorical("s", 2)
        controls = [m.control(f"u{i}", n) for i, n in enumerate(sizes)]
        table = np.ones((2, 2, *sizes)) / 2
        m.transition(s, given=(s,), by=controls, table=table)
    planner = m.build().factors["planner[l]"]
    planner.set_policy_posterior(np.log(np.maximum(q_pi, 1e-300)))  # gamma = 1, uniform E: q_pi back
    return planner


def test_enumeration_counts_and_order() -> None:
    policies = enumerate_policies([2, 3], 2)
    assert policies.shape == (36, 2, 2) == (count_policies([2, 3], 2), 2, 2)
    assert policies[0].tolist() == [[0, 0], [0, 0]] and policies[1].tolist() == [[0, 0], [0, 1]]
    assert policies[-1].tolist() == [[1, 2], [1, 2]]
    assert len({p.tobytes() for p in policies}) == 36


def test_deterministic_and_marginal_selection() -> None:
    q_pi = np.array([0.30, 0.05, 0.05, 0.0, 0.35, 0.25])  # policies (u0, u1) in product order
    planner = planner_with(q_pi / q_pi.sum())
    assert MostProbablePolicy().select(planner) == {"u0": 1, "u1": 1}
    # marginals: u0 -> [0.4, 0.6]; u1 -> [0.3, 0.4, 0.3]
    np.testing.assert_allclose(planner.controls[0].probs, [0.4, 0.6], atol=1e-12)
    np.testing.assert_allclose(planner.controls[1].probs, [0.30, 0.40, 0.30], atol=1e-12)
    assert MostProbableActions().select(planner) == {"u0": 1, "u1": 1}


def test_sampled_selection_follows_q_pi_with_an_explicit_generator() -> None:
    q_pi = np.array([0.5, 0.1, 0.1, 0.1, 0.1, 0.1])
    planner = planner_with(q_pi)
    n = 20000
    selection = SampledPolicy(np.random.default_rng(0))
    counts = np.zeros((2, 3))
    for _ in range(n):
        chosen = selection.select(planner)
        counts[chosen["u0"], chosen["u1"]] += 1
    expected = q_pi.reshape(2, 3) * n
    assert np.all(np.abs(counts - expected) < 5 * np.sqrt(expected))  # 5 standard deviations
    # randomness only from the Generator: the same seed gives the same sequence of draws
    def draws(seed: int) -> list[dict]:
        chooser = SampledPolicy(np.random.default_rng(seed))
        return [chooser.select(planner) for _ in range(30)]
    assert draws(1) == draws(1) and draws(1) != draws(2)
    # alpha sharpens: a large alpha always picks the most probable policy
    sharp = SampledPolicy(np.random.default_rng(2), alpha=200.0)
    assert all(sharp.select(planner) == {"u0": 0, "u1": 0} for _ in range(50))


@pytest.mark.parametrize("alpha", [1.0, 0.3, 16.0])
def test_a_drawn_policy_is_the_one_numpy_choice_draws_from_the_same_generator(alpha: float) -> None:
    """planner.draw against the oracle rng.choice(len(p), p=softmax(alpha ln q)), same seed: the
    same index and the same state of the generator after it, on q(pi) with zeros and near-ties."""
    source = np.random.default_rng(5)
    for trial in range(200):
        q = source.dirichlet(np.full(20, 0.4))
        q[source.random(20) < 0.2] = 0.0
        planner = planner_with(q / q.sum(), sizes=(4, 5))
        p = softmax(alpha * log_stable(planner.q_pi))
        ours, theirs = np.random.default_rng(trial), np.random.default_rng(trial)
        assert planner.draw(ours, alpha) == theirs.choice(len(p), p=p)
        assert ours.random() == theirs.random()


def test_the_policy_posterior_matches_its_numpy_formulas() -> None:
    planner = planner_with(np.full(6, 1 / 6))
    rng = np.random.default_rng(3)
    neg_efe = rng.normal(0.0, 3.0, 6)
    planner.gamma, planner.log_policy_prior = 1.7, np.log(rng.dirichlet(np.ones(6)))
    planner.set_policy_posterior(neg_efe)
    logits = 1.7 * neg_efe + planner.log_policy_prior
    np.testing.assert_allclose(planner.q_pi, softmax(logits), rtol=0, atol=1e-15)
    np.testing.assert_allclose(planner._log_p_pi, logits - np.log(np.exp(logits - logits.max()).sum()) - logits.max(),
                               rtol=0, atol=1e-13)
    for column, control in enumerate(planner.controls):
        expected = np.bincount(planner.policies[:, 0, column], weights=softmax(logits), minlength=control.size)
        np.testing.assert_allclose(control.probs, expected, rtol=0, atol=1e-15)
        np.testing.assert_allclose(planner.action_marginal(column), expected, rtol=0, atol=1e-15)


def test_drawing_without_a_distribution_is_refused_by_name() -> None:
    m = Model("fresh")
    with m.level("l"):
        s = m.categorical("s", 2)
        u = m.control("u", 2)
        m.transition(s, given=(s,), by=(u,), table=np.ones((2, 2, 2)) / 2)
    planner = m.build().factors["planner[l]"]
    with pytest.raises(ModelError, match="has not planned yet"):
        planner.draw(np.random.default_rng(0))
    with pytest.raises(ModelError, match="has not planned yet"):
        planner.action_marginal(0)
    planner.set_policy_posterior(np.array([0.0, np.nan]))
    with pytest.raises(NormalisationError, match="NaN"):
        SampledPolicy(np.random.default_rng(0)).select(planner)
    with pytest.raises(ShapeError, match="neg_efe has shape"):
        planner.set_policy_posterior(np.zeros(3))
