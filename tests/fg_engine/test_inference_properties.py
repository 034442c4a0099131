"""Property tests (hypothesis) of discrete state inference on random models with sparse dependencies.

- beliefs stay normalised under both schedules and the planner's outputs are distributions;
- sequential coordinate ascent never raises the free energy across a sweep (multi-factor too);
- for one state factor, F at the exact posterior equals -ln p(o) by brute-force enumeration.
"""
from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fg_engine import Categorical, Control, Scheduler
from fg_engine.discrete import CoordinateAscent, ParallelFixedPoint
from fg_engine.interop.pymdp import LEVEL, declare
from fg_engine.interop.random_models import Structure, random_pomdp, random_structure

SETTINGS = settings(max_examples=40, deadline=None)


def build(seed: int, max_factors: int = 3):
    rng = np.random.default_rng(seed)
    structure = random_structure(rng, max_factors=max_factors, max_policy_len=2, max_policies=200)
    pomdp = random_pomdp(rng, structure, steps=3, concentration=float(rng.choice([0.3, 1.0, 3.0])))
    arrays = pomdp.arrays()
    arrays.pop("num_controls")
    model = declare(**arrays)
    return model.build(), pomdp, rng


def observe(graph, obs) -> None:
    for m, o in enumerate(obs):
        graph.observe(f"o{m}", o)


def states(graph) -> list[Categorical]:
    return [v for v in graph.level_variables(LEVEL) if type(v) is Categorical]


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), parallel=st.booleans())
def test_beliefs_stay_normalised(seed: int, parallel: bool) -> None:
    graph, pomdp, _ = build(seed)
    if parallel:
        graph.level(LEVEL).rules[Categorical] = ParallelFixedPoint(8)
    scheduler = Scheduler(graph)
    planner = graph.factors[f"planner[{LEVEL}]"]
    for obs in pomdp.observations:
        observe(graph, obs)
        scheduler.step()
        for v in graph.level_variables(LEVEL):
            assert np.all(v.probs >= 0) and abs(v.probs.sum() - 1.0) < 1e-12, v.name
        assert abs(planner.q_pi.sum() - 1.0) < 1e-12 and np.all(planner.q_pi >= 0)
        for c in (v for v in graph.level_variables(LEVEL) if isinstance(v, Control)):
            assert c.value is not None and 0 <= c.value < c.size


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
def test_coordinate_ascent_never_raises_free_energy(seed: int) -> None:
    graph, pomdp, rng = build(seed)
    variables = states(graph)
    for v in variables:  # start away from the uniform point, as a later tick would
        v.probs = rng.dirichlet(np.ones(v.size))
    for obs in pomdp.observations:
        observe(graph, obs)
        energies = [graph.free_energy(LEVEL)]
        for _ in range(6):
            for v in variables:  # one variable at a time, checking after each coordinate update
                CoordinateAscent.sweep_once(graph, [v])
                energies.append(graph.free_energy(LEVEL))
        steps = np.diff(energies)
        assert steps.max() <= 1e-10 * max(1.0, abs(energies[0])), steps.max()


def brute_force_log_evidence(pomdp, obs) -> float:
    """ln p(o) = ln sum_s D(s) prod_m A_m[o_m, s] for one state factor."""
    s = pomdp.structure
    total = 0.0
    for state in range(s.num_states[0]):
        p = pomdp.D[0][state]
        for m in range(len(s.num_obs)):
            p *= pomdp.A[m][obs[m], state]
        total += p
    return float(np.log(total))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), num_states=st.integers(2, 6),
       num_obs=st.lists(st.integers(2, 5), min_size=1, max_size=3))
def test_single_factor_free_energy_is_minus_log_evidence(seed: int, num_states: int, num_obs: list[int]) -> None:
    rng = np.random.default_rng(seed)
    structure = Structure((num_states,), tuple(num_obs), (2,), tuple((0,) for _ in num_obs), ((0,),), 1)
    pomdp = random_pomdp(rng, structure, steps=1, concentration=2.0)
    arrays = pomdp.arrays()
    arrays.pop("num_controls")
    graph = declare(**arrays).build()
    observe(graph, pomdp.observations[0])
    Scheduler(graph).run_level(LEVEL, only=Categorical)
    # the exact posterior, by enumeration as well
    joint = np.array([pomdp.D[0][k] * np.prod([pomdp.A[m][o, k] for m, o in enumerate(pomdp.observations[0])])
                      for k in range(num_states)])
    np.testing.assert_allclose(states(graph)[0].probs, joint / joint.sum(), rtol=0, atol=1e-12)
    expected = -brute_force_log_evidence(pomdp, pomdp.observations[0])
    assert abs(graph.free_energy(LEVEL) - expected) < 1e-9 * max(1.0, abs(expected))


def test_free_energy_bounds_log_evidence_for_several_factors() -> None:
    """Mean-field F is an upper bound on -ln p(o) (joint enumeration) for any number of factors."""
    for seed in range(5):
        graph, pomdp, _ = build(1000 + seed)
        s = pomdp.structure
        obs = pomdp.observations[0]
        observe(graph, obs)
        Scheduler(graph).run_level(LEVEL, only=Categorical)
        evidence = 0.0
        for joint in itertools.product(*[range(n) for n in s.num_states]):
            p = np.prod([pomdp.D[f][joint[f]] for f in range(len(s.num_states))])
            for m, deps in enumerate(s.A_dependencies):
                p *= pomdp.A[m][(obs[m], *[joint[d] for d in deps])]
            evidence += p
        assert graph.free_energy(LEVEL) >= -np.log(evidence) - 1e-9
