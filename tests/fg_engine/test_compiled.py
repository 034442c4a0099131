"""Fused plans by default compute what the general rules compute (the general path is the oracle).

The general path is the same scheduler with `lowerings=Lowerings()` (nothing lowers)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fg_engine import Categorical, MessageFactor, Model, Scheduler
from fg_engine.discrete import CoordinateAscent, ParallelFixedPoint
from fg_engine.discrete.factors import TransitionStep
from fg_engine.discrete.fused_inference import FusedInference
from fg_engine.discrete.fused_planner import FusedPlanning
from fg_engine.discrete.tensors import contract
from fg_engine.interop.pymdp import LEVEL, declare, from_arrays
from fg_engine.interop.random_models import random_pomdp, random_structure
from fg_engine.lowering import Lowerings
from fg_engine.variables import Control

TOL = 1e-12


def pomdps(seed: int, n: int):
    rng = np.random.default_rng(seed)
    return [random_pomdp(rng, random_structure(rng, max_policies=300), steps=3) for _ in range(n)]


def test_the_facade_runs_fused_by_default_and_matches_the_general_facade() -> None:
    for pomdp in pomdps(7, 12):
        general, fused = from_arrays(**pomdp.arrays(), lowerings=Lowerings()), from_arrays(**pomdp.arrays())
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
        running = fused.scheduler.running_rules(LEVEL)
        assert isinstance(running[Categorical], FusedInference) and not running[Categorical].mixed
        assert isinstance(running[Control], FusedPlanning)
        assert isinstance(general.scheduler.running_rules(LEVEL)[Categorical], ParallelFixedPoint)


@pytest.mark.parametrize("rule", [lambda: ParallelFixedPoint(16), lambda: CoordinateAscent()], ids=["parallel", "sequential"])
def test_fused_scheduler_ticks_match_the_general_rules(rule) -> None:
    for pomdp in pomdps(11, 8):
        arrays = pomdp.arrays()
        arrays.pop("num_controls")
        graphs = [declare(**arrays).build() for _ in range(2)]
        for g in graphs:
            g.level(LEVEL).rules[Categorical] = rule()
        schedulers = [Scheduler(graphs[0], lowerings=Lowerings()), Scheduler(graphs[1])]
        for obs in pomdp.observations:
            for g, s in zip(graphs, schedulers):
                for m, o in enumerate(obs):
                    g.observe(f"o{m}", o)
                s.step()
            for name, v in graphs[0].variables.items():
                np.testing.assert_allclose(v.probs, graphs[1].variables[name].probs, rtol=0, atol=1e-9)
            np.testing.assert_allclose(schedulers[0].free_energy_trace(LEVEL), schedulers[1].free_energy_trace(LEVEL),
                                       rtol=0, atol=1e-9)
        assert isinstance(schedulers[1].running_rules(LEVEL)[Categorical], FusedInference)


def test_two_level_example_runs_the_same_trajectory_fused_by_default() -> None:
    path = Path(__file__).resolve().parents[2] / "examples" / "two_level.py"
    spec = importlib.util.spec_from_file_location("two_level_for_fused", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    runs = []
    for lowerings in (Lowerings(), None):  # a modality without datum (gap), a transition without control, events
        graph = example.build_model().build()
        scheduler, rng, cell, trace = Scheduler(graph, lowerings=lowerings), np.random.default_rng(5), 2, []
        for _ in range(12):
            graph.observe("where", int(rng.choice(5, p=example.position_sensor()[:, cell])))
            events = scheduler.step()
            cell = min(max(cell + [-1, 0, 1][graph.variable("move").value], 0), 4)
            trace.append((cell, len(events), graph.variable("item").probs.copy(), graph.variable("target").probs.copy()))
        runs.append(trace)
    assert isinstance(scheduler.running_rules("walk")[Categorical], FusedInference)
    for a, b in zip(*runs, strict=True):
        assert a[:2] == b[:2]
        np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-9)
        np.testing.assert_allclose(a[3], b[3], rtol=0, atol=1e-9)


class Coupling(MessageFactor):
    """exp(table[a, b]) over two categoricals: a message factor kind with no lowering."""

    kind = "coupling"

    def __init__(self, name: str, a: Categorical, b: Categorical, table: np.ndarray, level: str) -> None:
        super().__init__(name, (a, b), level)
        self.table = table

    def log_message(self, target: Categorical) -> np.ndarray:
        position = self.variables.index(target)
        return contract(self.table, [v.probs for v in self.variables], keep=position)

    def energy(self) -> float:
        return -float(contract(self.table, [v.probs for v in self.variables]))


def mixed_model(rng: np.random.Generator) -> Model:
    """Three states with likelihoods (lowered), a coupling between two of them (not lowered)."""
    m = Model("mixed")
    with m.level("only"):
        s = [m.categorical(f"s{i}", n, prior=rng.dirichlet(np.ones(n))) for i, n in enumerate((3, 2, 4))]
        m.likelihood("o0", of=(s[0], s[1]), table=rng.dirichlet(np.ones(3), size=(3, 2)).transpose(2, 0, 1))
        m.likelihood("o1", of=s[2], table=rng.dirichlet(np.ones(2), size=4).T)
        m.add_factor(Coupling("c", s[1], s[2], rng.normal(size=(2, 4)), "only"))
    return m


@pytest.mark.parametrize("rule", [lambda: ParallelFixedPoint(16), lambda: CoordinateAscent()], ids=["parallel", "sequential"])
def test_a_level_with_an_unlowerable_factor_runs_mixed_and_equals_the_general_path(rule) -> None:
    rng = np.random.default_rng(3)
    for trial in range(5):
        seed = int(rng.integers(1 << 30))
        graphs = [mixed_model(np.random.default_rng(seed)).build() for _ in range(2)]
        for g in graphs:
            g.level("only").rules[Categorical] = rule()
        schedulers = [Scheduler(graphs[0], lowerings=Lowerings()), Scheduler(graphs[1])]
        for step in range(4):
            obs = (int(rng.integers(3)), int(rng.integers(2)))
            for g, s in zip(graphs, schedulers):
                g.observe("o0", obs[0])
                g.observe("o1", obs[1])
                s.step()
            for name, v in graphs[0].variables.items():
                np.testing.assert_allclose(v.probs, graphs[1].variables[name].probs, rtol=0, atol=1e-10)
        running = schedulers[1].running_rules("only")[Categorical]
        assert isinstance(running, FusedInference) and running.mixed
        assert [[f.name for f in fs] for fs in running.general] == [[], ["c"], ["c"]]


def chain() -> Model:
    m = Model("unrolled")
    with m.level("time"):
        s0, s1 = m.categorical("s0", 2, prior=[0.8, 0.2]), m.categorical("s1", 2)
        m.add_factor(TransitionStep("step", s1, (s0,), np.array([[0.9, 0.3], [0.1, 0.7]])))
        m.likelihood("o", of=s1, table=np.array([[0.6, 0.1], [0.4, 0.9]]))
    return m


def test_unrolled_transition_steps_lower_too() -> None:
    graphs = [chain().build() for _ in range(2)]
    schedulers = [Scheduler(graphs[0], lowerings=Lowerings()), Scheduler(graphs[1])]
    for g, s in zip(graphs, schedulers):
        g.observe("o", 1)
        s.step()
    running = schedulers[1].running_rules("time")[Categorical]
    assert isinstance(running, FusedInference) and not running.mixed
    for name in ("s0", "s1"):
        np.testing.assert_allclose(graphs[0].variable(name).probs, graphs[1].variable(name).probs, rtol=0, atol=1e-12)


def plans_alike(structure, rng: np.random.Generator, trials: int):
    """For each of `trials` random POMDPs of `structure`: the general and the fused facade give the
    same neg_efe and q_pi at every step; yields the fused facade's packed planner."""
    for _ in range(trials):
        pomdp = random_pomdp(rng, structure, steps=3)
        general, fused = from_arrays(**pomdp.arrays(), lowerings=Lowerings()), from_arrays(**pomdp.arrays())
        for obs in pomdp.observations:
            general.infer_states(obs), fused.infer_states(obs)
            (qa, ga), (qb, gb) = general.infer_policies(), fused.infer_policies()
            np.testing.assert_allclose(ga, gb, rtol=0, atol=TOL)
            np.testing.assert_allclose(qa, qb, rtol=0, atol=TOL)
            action = general.sample_action()
            general.update_empirical_prior(action), fused.update_empirical_prior(action)
        yield fused.scheduler.running_rules(LEVEL)[Control].planners[0]


def test_policy_independent_factors_are_contracted_first_and_still_agree() -> None:
    """Factor 1 takes no choice and depends only on itself (contracted once per step); factor 2
    takes no choice but depends on the controlled factor 0 (stays in the policy loop)."""
    from fg_engine.interop.random_models import Structure

    structure = Structure((3, 2, 2), (3, 2, 2), (3, 1, 1), ((0, 1), (1, 2), (1,)), ((0,), (1,), (0, 2)), 2)
    for packed in plans_alike(structure, np.random.default_rng(4), trials=4):
        assert [[s.name for s in states] for _, _, states, *_ in packed.reductions] == [["s1"], ["s1"], ["s1"]]


def test_every_level_is_planned_at_the_first_tick_even_one_that_runs_later() -> None:
    """A level woken only by a later event is lowered (and its kernels compiled) at step 0."""
    from fg_engine import OnEvent
    from fg_engine.defaults import default_lowerings

    class Recording(Lowerings):
        def __init__(self) -> None:
            super().__init__()
            self.asked: set[str] = set()
            self.inner = default_lowerings()

        def find(self, factor):
            self.asked.add(factor.level)
            return self.inner.find(factor)

    m = Model("late")
    with m.level("late", clock=OnEvent(at_start=False)):
        m.likelihood("seen", of=m.categorical("x", 2), table=np.eye(2))
    with m.level("now", parent="late"):
        m.categorical("y", 2)
    graph, lowerings = m.build(), Recording()
    scheduler = Scheduler(graph, lowerings=lowerings)
    scheduler.step()
    assert lowerings.asked == {"late", "now"}
    assert isinstance(scheduler.running_rules("late")[Categorical], FusedInference)
    np.testing.assert_allclose(graph.variable("x").probs, [0.5, 0.5])   # planned, not run


def test_a_modality_whose_other_dependencies_take_too_many_actions_to_cache_still_agrees() -> None:
    """17 x 17 joint actions of the transitions of the modality's dependencies 1 and 2 exceed
    fused_efe.MAX_KEYS: that modality is recomputed per policy instead of cached."""
    from fg_engine.discrete.fused_efe import MAX_KEYS
    from fg_engine.interop.random_models import Structure

    structure = Structure((2, 3, 3), (2, 3), (1, 17, 17), ((0, 1, 2), (1,)), ((0,), (1,), (2,)), 1)
    assert 17 * 17 > MAX_KEYS
    pomdp = random_pomdp(np.random.default_rng(8), structure, steps=2)
    general, fused = from_arrays(**pomdp.arrays(), lowerings=Lowerings()), from_arrays(**pomdp.arrays())
    for obs in pomdp.observations:
        general.infer_states(obs), fused.infer_states(obs)
        (qa, ga), (qb, gb) = general.infer_policies(), fused.infer_policies()
        np.testing.assert_allclose(ga, gb, rtol=0, atol=TOL)
        action = general.sample_action()
        general.update_empirical_prior(action), fused.update_empirical_prior(action)


@pytest.mark.parametrize("num_obs, folded", [((5, 3, 4), [1, 0, 0]), ((5, 2), [1, 1]), ((5, 7), [1, 0])],
                         ids=["one-of-three", "two-parents", "too-many-outcomes"])
def test_transitions_folded_into_their_modalities_at_the_last_step_still_agree(num_obs, folded) -> None:
    """A transition whose target is the one dependency of every modality over it is folded into
    them at the last step (fused_efe), when that costs fewer products: factor 0 of each case; a
    target that also feeds a modality over two factors is not (the first case's 1 and 2), nor one
    whose 7 outcomes over 12 parent configurations cost more folded (the last case's 1)."""
    from fg_engine.interop.random_models import Structure

    if len(num_obs) == 3:
        structure = Structure((4, 3, 3), num_obs, (3, 2, 2), ((0,), (1, 2), (2,)), ((0,), (1,), (2,)), 2)
    else:
        structure = Structure((4, 3), num_obs, (3, 2), ((0,), (1,)), ((0,), (0, 1)), 3)
    for packed in plans_alike(structure, np.random.default_rng(12), trials=3):
        assert packed.fold[-1, :len(folded)].tolist() == folded and not packed.fold[:-1].any()


def test_tables_over_the_same_variables_share_a_slot_and_give_the_general_messages() -> None:
    """Two likelihoods over (s, t) share one summed slot, one over (t, s) (another order) and one
    over (s, u) keep their own; with one of the sharing pair without datum at some steps, the
    fused beliefs equal the general rules' (the oracle)."""
    rng = np.random.default_rng(4)

    def build():
        m = Model("shared")
        with m.level(LEVEL):
            s, t, u = m.categorical("s", 3), m.categorical("t", 4), m.categorical("u", 2)
            for name, of, shape in (("a", (s, t), (5, 3, 4)), ("b", (s, t), (2, 3, 4)), ("c", (t, s), (3, 4, 3)),
                                    ("d", (s, u), (4, 3, 2))):
                m.likelihood(name, of=of, table=tables[name])
        return m.build()

    tables = {name: rng.dirichlet(np.ones(shape[0]), size=shape[1:]).transpose(-1, *range(len(shape) - 1))
              for name, shape in (("a", (5, 3, 4)), ("b", (2, 3, 4)), ("c", (3, 4, 3)), ("d", (4, 3, 2)))}
    graphs = [build(), build()]
    schedulers = [Scheduler(graphs[0], lowerings=Lowerings()), Scheduler(graphs[1])]
    for step in range(6):
        observed = {"a": step % 5, "c": (2 * step) % 3, "d": step % 4}
        if step % 2 == 0:
            observed["b"] = step % 2
        for g, sch in zip(graphs, schedulers):
            for port, value in observed.items():
                g.observe(port, value)
            sch.step()                          # b's datum is used, then forgotten: no datum at odd steps
        for name in ("s", "t", "u"):
            np.testing.assert_allclose(graphs[0].variables[name].probs, graphs[1].variables[name].probs, rtol=0, atol=TOL)
    packed = schedulers[1].running_rules(LEVEL)[Categorical].packed
    assert packed.members == [[0, 1], [2], [3]] and len(packed.mod_len) == 3
