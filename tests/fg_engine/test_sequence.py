"""Sequence inference over a horizon (VMP on the unrolled graph) against numpy and enumeration."""
from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fg_engine import Model
from fg_engine.discrete.sequence import infer_sequence
from fg_engine.discrete.tensors import log_stable, softmax


def chain(seed: int, n: int = 3, n_obs: int = 3, n_u: int = 2, concentration: float = 1.0):
    rng = np.random.default_rng(seed)
    A = np.moveaxis(rng.dirichlet(np.full(n_obs, concentration), size=n), -1, 0)      # (o, s)
    B = np.moveaxis(rng.dirichlet(np.full(n, concentration), size=(n, n_u)), -1, 0)  # (s', s, u)
    D = rng.dirichlet(np.ones(n))
    m = Model("chain")
    with m.level("hmm"):
        s = m.categorical("s", n, prior=D)
        u = m.control("u", n_u)
        m.transition(s, given=(s,), by=u, table=B)
        m.likelihood("o", of=s, table=A)
    return m.build(), A, B, D, rng


def test_fixed_point_equations_hold() -> None:
    """Each q(s_t) = softmax(ln A[o_t] + [t=0] ln D + ln B_{u_{t-1}} q_{t-1} + ln B_{u_t}^T q_{t+1})."""
    for seed in range(6):
        graph, A, B, D, rng = chain(seed)
        T = 5
        obs = [int(x) for x in rng.integers(3, size=T)]
        acts = [int(x) for x in rng.integers(2, size=T - 1)]
        post = infer_sequence(graph, "hmm", [{"o": o} for o in obs], [{"u": a} for a in acts])
        q = [p["s"] for p in post.marginals]
        lnA, lnB, lnD = log_stable(A), log_stable(B), log_stable(D)
        for t in range(T):
            x = lnA[obs[t]].copy()
            x += lnD if t == 0 else lnB[:, :, acts[t - 1]] @ q[t - 1]
            if t < T - 1:
                x += lnB[:, :, acts[t]].T @ q[t + 1]
            np.testing.assert_allclose(q[t], softmax(x), rtol=0, atol=1e-9)


def exact_log_evidence(A, B, D, obs, acts) -> float:
    total = 0.0
    for path in itertools.product(range(len(D)), repeat=len(obs)):
        p = D[path[0]] * A[obs[0], path[0]]
        for t in range(1, len(obs)):
            p *= B[path[t], path[t - 1], acts[t - 1]] * A[obs[t], path[t]]
        total += p
    return float(np.log(total))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), horizon=st.integers(1, 4))
def test_free_energy_bounds_the_exact_log_evidence(seed: int, horizon: int) -> None:
    graph, A, B, D, rng = chain(seed, concentration=2.0)
    obs = [int(x) for x in rng.integers(3, size=horizon)]
    acts = [int(x) for x in rng.integers(2, size=horizon - 1)]
    post = infer_sequence(graph, "hmm", [{"o": o} for o in obs], [{"u": a} for a in acts])
    exact = -exact_log_evidence(A, B, D, obs, acts)
    assert post.free_energy >= exact - 1e-9
    if horizon == 1:  # one slice: mean field is exact
        assert abs(post.free_energy - exact) < 1e-9


def test_deterministic_chain_recovers_the_path_and_future_evidence_reaches_the_past() -> None:
    """A permutation chain with a flat prior: only the last observation is informative, and
    smoothing carries it back to t = 0 through the known actions."""
    n = 4
    shift = np.stack([np.roll(np.eye(n), k, axis=0) for k in (1, 2)], axis=-1)  # u=0: +1, u=1: +2
    A = np.full((n, n), 1.0 / n)
    A_last = np.eye(n) * 0.96 + 0.01
    m = Model("ring")
    with m.level("ring"):
        s = m.categorical("s", n)
        u = m.control("u", 2)
        m.transition(s, given=(s,), by=u, table=shift)
        m.likelihood("blur", of=s, table=A)
        m.likelihood("sharp", of=s, table=A_last)
    graph = m.build()
    acts = [0, 1, 0]
    obs = [{"blur": 0}, {"blur": 1}, {"blur": 2}, {"sharp": 3}]
    post = infer_sequence(graph, "ring", obs, [{"u": a} for a in acts])
    start = (3 - sum(1 if a == 0 else 2 for a in acts)) % n
    path = [start]
    for a in acts:
        path.append((path[-1] + (1 if a == 0 else 2)) % n)
    for t, marginal in enumerate(post.marginals):
        assert int(np.argmax(marginal["s"])) == path[t]
        assert marginal["s"][path[t]] > 0.9
