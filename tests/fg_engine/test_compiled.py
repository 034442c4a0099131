"""The fused plan computes what the general rules compute (the general path is the oracle)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fg_engine import Categorical, Model, Scheduler
from fg_engine.discrete import ParallelFixedPoint
from fg_engine.discrete.compiled import FusedParallel, FusedSequential, compile_level
from fg_engine.errors import ModelError
from fg_engine.interop.pymdp import LEVEL, declare, from_arrays
from fg_engine.interop.random_models import random_pomdp, random_structure

TOL = 1e-12


def pomdps(seed: int, n: int):
    rng = np.random.default_rng(seed)
    return [random_pomdp(rng, random_structure(rng, max_policies=300), steps=3) for _ in range(n)]


def test_fused_facade_matches_the_general_facade() -> None:
    for pomdp in pomdps(7, 12):
        general, fused = from_arrays(**pomdp.arrays()), from_arrays(**pomdp.arrays()).compile()
        for obs in pomdp.observations:
            for a, b in zip(general.infer_states(obs), fused.infer_states(obs), strict=True):
                np.testing.assert_allclose(a, b, rtol=0, atol=TOL)
            (qa, ga), (qb, gb) = general.infer_policies(), fused.infer_policies()
            np.testing.assert_allclose(ga, gb, rtol=0, atol=TOL)
            np.testing.assert_allclose(qa, qb, rtol=0, atol=TOL)
            action = general.sample_action()
            np.testing.assert_array_equal(action, fused.sample_action())
            general.update_empirical_prior(action)
            fused.update_empirical_prior(action)


@pytest.mark.parametrize("schedule", [FusedParallel(16), FusedSequential()], ids=["parallel", "sequential"])
def test_fused_scheduler_ticks_match_the_general_rules(schedule) -> None:
    for pomdp in pomdps(11, 8):
        arrays = pomdp.arrays()
        arrays.pop("num_controls")
        graphs = [declare(**arrays).build() for _ in range(2)]
        if isinstance(schedule, FusedParallel):
            graphs[0].level(LEVEL).rules[Categorical] = ParallelFixedPoint(16)
        compile_level(graphs[1], LEVEL, schedule=schedule)
        schedulers = [Scheduler(g) for g in graphs]
        for obs in pomdp.observations:
            for g, s in zip(graphs, schedulers):
                for m, o in enumerate(obs):
                    g.observe(f"o{m}", o)
                s.step()
            for name, v in graphs[0].variables.items():
                np.testing.assert_allclose(v.probs, graphs[1].variables[name].probs, rtol=0, atol=1e-9)
            np.testing.assert_allclose(schedulers[0].free_energy_trace(LEVEL), schedulers[1].free_energy_trace(LEVEL),
                                       rtol=0, atol=1e-9)


def test_fused_two_level_example_runs_the_same_trajectory() -> None:
    path = Path(__file__).resolve().parents[2] / "examples" / "two_level.py"
    spec = importlib.util.spec_from_file_location("two_level_for_fused", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    runs = []
    for fused in (False, True):
        graph = example.build_model().build()
        if fused:  # a modality without datum (gap), a transition without control (target), events
            compile_level(graph, "errand")
            compile_level(graph, "walk")
        scheduler, rng, cell, trace = Scheduler(graph), np.random.default_rng(5), 2, []
        for _ in range(12):
            graph.observe("where", int(rng.choice(5, p=example.position_sensor()[:, cell])))
            events = scheduler.step()
            cell = min(max(cell + [-1, 0, 1][graph.variable("move").value], 0), 4)
            trace.append((cell, len(events), graph.variable("item").probs.copy(), graph.variable("target").probs.copy()))
        runs.append(trace)
    for a, b in zip(*runs, strict=True):
        assert a[:2] == b[:2]
        np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(a[3], b[3], rtol=0, atol=1e-9)


def test_level_with_a_foreign_message_factor_does_not_compile() -> None:
    from fg_engine.discrete.factors import TransitionStep

    m = Model("unrolled")
    with m.level("time"):
        s0, s1 = m.categorical("s0", 2), m.categorical("s1", 2)
        m.add_factor(TransitionStep("step", s1, (s0,), np.eye(2)))
    with pytest.raises(ModelError, match="step"):
        compile_level(m.build(), "time")


def test_policy_independent_factors_are_contracted_first_and_still_agree() -> None:
    """Factor 1 takes no choice and depends only on itself (contracted once per step); factor 2
    takes no choice but depends on the controlled factor 0 (stays in the policy loop)."""
    from fg_engine.interop.random_models import Structure

    structure = Structure((3, 2, 2), (3, 2, 2), (3, 1, 1), ((0, 1), (1, 2), (1,)), ((0,), (1,), (0, 2)), 2)
    rng = np.random.default_rng(4)
    for _ in range(4):
        pomdp = random_pomdp(rng, structure, steps=3)
        general, fused = from_arrays(**pomdp.arrays()), from_arrays(**pomdp.arrays()).compile()
        packed = fused.graph.level(LEVEL).rules[type(fused.controls[0])].planners[0]
        assert [[s.name for s in states] for _, _, states in packed.reductions] == [["s1"], ["s1"], ["s1"]]
        for obs in pomdp.observations:
            general.infer_states(obs), fused.infer_states(obs)
            (qa, ga), (qb, gb) = general.infer_policies(), fused.infer_policies()
            np.testing.assert_allclose(ga, gb, rtol=0, atol=TOL)
            np.testing.assert_allclose(qa, qb, rtol=0, atol=TOL)
            action = general.sample_action()
            general.update_empirical_prior(action), fused.update_empirical_prior(action)
