"""Action selection from q(pi): deterministic, sampled with an explicit Generator, marginal."""
from __future__ import annotations

import numpy as np

from fg_engine import Model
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
