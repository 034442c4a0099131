"""Models of the pymdp agreement test declared directly with the DSL and run by the scheduler.

Named variables, transition axes listed in another order than pymdp's (the DSL reorders them),
the engine's time advance instead of the facade: the numbers are still pymdp's.
"""
from __future__ import annotations

import numpy as np

from fg_engine import Categorical, Model, Scheduler
from fg_engine.discrete import ParallelFixedPoint
from fg_engine.interop import reference
from pymdp_cases import STRUCTURES, TOL, assert_step_agrees, models


def run_scheduler(model: Model, states, controls, ports, observations, level: str) -> list[dict]:
    graph = model.build()
    scheduler = Scheduler(graph)
    planner = graph.factors[f"planner[{level}]"]
    out = []
    for obs in observations:
        for port, o in zip(ports, obs):
            graph.observe(port, o)
        scheduler.step()
        out.append(dict(qs=[s.probs.copy() for s in states], q_pi=planner.q_pi.copy(),
                        neg_efe=planner.neg_efe.copy(), action=np.array([c.value for c in controls])))
    return out


def single_factor_model(pomdp) -> tuple:
    """Structure 0: one factor, one modality; the engine's default coordinate ascent is exact."""
    m = Model("light")
    with m.level("room"):
        lamp = m.categorical("lamp", ["off", "dim", "bright"], prior=pomdp.D[0])
        switch = m.control("switch", ["down", "keep", "up"])
        m.transition(lamp, given=(lamp,), by=switch, table=pomdp.B[0])
        m.likelihood("glow", of=lamp, table=pomdp.A[0], outcomes=["dark", "faint", "lit", "glare"])
        m.preference("glow", log_c=pomdp.C[0])
        m.planner(policy_len=3, gamma=pomdp.gamma, policy_prior=pomdp.E)
    return m, [lamp], [switch], ["glow"]


def two_factor_model(pomdp) -> tuple:
    """Structure 1: B[1] over (door', robot, door, push), declared as (door', push, robot, door)."""
    m = Model("door")
    with m.level("house"):
        robot = m.categorical("robot", ["hall", "kitchen", "garden"], prior=pomdp.D[0])
        door = m.categorical("door", ["shut", "open"], prior=pomdp.D[1])
        walk = m.control("walk", 2)
        push = m.control("push", 3)
        m.transition(robot, given=(robot,), by=(walk,), table=pomdp.B[0])
        m.transition(door, given=(push, robot, door), table=np.transpose(pomdp.B[1], (0, 3, 1, 2)))
        m.likelihood("where", of=robot, table=pomdp.A[0])
        # A[1] over (o, robot, door) declared over (o, door, robot)
        m.likelihood("draught", of=(door, robot), table=np.transpose(pomdp.A[1], (0, 2, 1)))
        m.preference("where", log_c=pomdp.C[0])
        m.preference("draught", log_c=pomdp.C[1])
        m.planner(policy_len=2, gamma=pomdp.gamma, policy_prior=pomdp.E)
    m.graph.level("house").rules[Categorical] = ParallelFixedPoint(16)
    return m, [robot, door], [walk, push], ["where", "draught"]


def test_single_factor_dsl_model_with_default_schedule_matches_pymdp() -> None:
    for pomdp in models(STRUCTURES[0], seed=100)[:4]:
        theirs = reference.run(pomdp)
        ours = run_scheduler(*single_factor_model(pomdp), pomdp.observations, "room")
        for a, b in zip(ours, theirs, strict=True):
            assert_step_agrees(a, b)
            np.testing.assert_array_equal(a["action"], b["action"])


def test_two_factor_dsl_model_with_reordered_axes_matches_pymdp() -> None:
    for pomdp in models(STRUCTURES[1], seed=101)[:4]:
        theirs = reference.run(pomdp)
        ours = run_scheduler(*two_factor_model(pomdp), pomdp.observations, "house")
        for a, b in zip(ours, theirs, strict=True):
            assert_step_agrees(a, b)
            np.testing.assert_array_equal(a["action"], b["action"])
        assert np.abs(ours[-1]["q_pi"] - theirs[-1]["q_pi"]).max() < TOL
