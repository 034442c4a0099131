"""One graph, two levels: a discrete approach level (declared with fg_engine's DSL, event-clocked)
above the continuous arm controller (models.haif), joined by the goal link
mu* = sum_k q(u=k) mu*_k and the controller's upward "goal reached" event.

Oracles, all computed here: q(u) = softmax(gamma (utility + state information gain)) for
one-step policies, the averaged goal q(u) @ mu*, the filtering posterior
normalise(B[:, :, a] q_prev * A[o, :]), and MuJoCo's own forward kinematics for the reached point.
"""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np
import pytest

from arms import compiled
from fg_engine import Model, Scheduler
from models.binding import ActionReader, ObservationBinding
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.events import EventParams
from models.haif.fixed_arm import declare_arm
from models.haif.links import link_goal_set
from models.haif.schedule import FlowParams
from robots.chain import extract_chain

# hand: where the hand is; approach: which goal the controller is sent to.
D = np.array([0.8, 0.1, 0.1])
A = np.array([[0.1, 0.9, 0.6],            # p(goal_reached = reached | hand)
              [0.9, 0.1, 0.4]])
C = np.array([1.0, 0.0])
B = np.zeros((3, 3, 2))                   # B[hand', hand, approach]
B[:, :, 0] = [[0.2, 0.0, 0.1], [0.7, 1.0, 0.5], [0.1, 0.0, 0.4]]
B[:, :, 1] = [[0.2, 0.1, 0.0], [0.1, 0.3, 0.0], [0.7, 0.6, 1.0]]
GAMMA = 3.0
THRESHOLD, TICKS = 0.02, 5
REACHED = 0


def entropy(p: np.ndarray) -> np.ndarray:
    return -np.sum(p * np.log(np.maximum(p, 1e-16)), axis=0)


def action_posterior(qs: np.ndarray) -> np.ndarray:
    """q(u) for one-step policies: softmax(gamma (qo . C + H[qo] - qs_u . H[A]))."""
    neg_efe = []
    for u in range(B.shape[2]):
        qs_u = B[:, :, u] @ qs
        qo = A @ qs_u
        neg_efe.append(qo @ C + entropy(qo) - qs_u @ entropy(A))
    logits = GAMMA * np.array(neg_efe)
    weights = np.exp(logits - logits.max())
    return weights / weights.sum()


def approach_model() -> Model:
    m = Model("hierarchy")
    with m.level("task", clock="event"):
        hand = m.categorical("hand", ["away", "at_a", "at_b"], prior=D)
        approach = m.control("approach", ["to_a", "to_b"])
        m.transition(hand, given=(hand,), by=(approach,), table=B)
        m.likelihood("arm.goal_reached", of=hand, table=A, outcomes=["reached", "not_reached"])
        m.preference("arm.goal_reached", log_c=C)
        m.planner(policy_len=1, gamma=GAMMA)
    return m


def ee_point(model, data, qpos, body, q) -> np.ndarray:
    data.qpos[qpos] = q
    mujoco.mj_forward(model, data)
    return data.xpos[body].copy()


@pytest.mark.parametrize("fused", [True, False], ids=["fused_plan", "general_rules"])
def test_discrete_level_sets_the_averaged_goal_and_goal_reached_updates_it_by_bayes(fused):
    model, data, ee, root = compiled("offset")
    chain = extract_chain(model, ee, root=root, data=data)
    qpos = model.jnt_qposadr[[model.joint(n).id for n in chain.names]]
    body = model.body(ee).id
    q_a = np.array([0.3, 0.4, -0.2, -0.8, 0.2, 0.9, 0.1])
    q_b = q_a + np.array([0.0, 0.7, 0.0, 0.3, 0.0, -0.2, 0.0])
    targets = np.array([ee_point(model, data, qpos, body, q) for q in (q_a, q_b)])
    assert np.linalg.norm(targets[0] - targets[1]) > 0.3

    m = approach_model()
    graph = m.build()
    controller = declare_arm(graph, "arm", "arm", chain, arm=ArmParams(velocity_precision=1e-4),
                             flow=FlowParams(fused=fused), parent="task",
                             events=EventParams(ee_tolerance=THRESHOLD, reached_ticks=TICKS,
                                                goal_reached_observation=REACHED))
    hand, approach = graph.variables["hand"], graph.variables["approach"]
    link_goal_set(graph, approach, controller, [GoalSet(ee_position=t) for t in targets])
    assert [level.name for level in graph.levels_top_down()] == ["task", "arm"]
    binding, reader = ObservationBinding(graph, controller.sensors()), ActionReader(graph, controller.actions)
    scheduler = Scheduler(graph)

    q, velocity = np.zeros(7), np.zeros(7)
    controller.reset({"joint": q})
    qs, goal, under = D.copy(), None, 0
    discrete_ticks, belief_distances = [], []
    for tick in range(400):
        qs_before, q_u_before, taken = hand.probs.copy(), approach.probs.copy(), approach.value
        sensed = ee_point(model, data, qpos, body, q)
        binding.feed({"joint": q, "joint_vel": velocity})
        events = scheduler.step()
        velocity = reader.read()[2:9]
        q = q + velocity / 30.0
        reached = [e for e in events if e.modality == "arm.goal_reached"]
        if tick == 0 or reached:
            if tick == 0:
                expected_qs = D                                            # no datum yet: the prior
            else:
                assert reached[0].observation == REACHED and under + 1 == TICKS  # N-th tick under threshold
                assert np.linalg.norm(sensed - goal) < THRESHOLD
                prior = B[:, :, taken] @ qs_before
                expected_qs = prior * A[REACHED] / np.sum(prior * A[REACHED])
            np.testing.assert_allclose(hand.probs, expected_qs, rtol=0, atol=1e-12)
            q_u = action_posterior(expected_qs)
            np.testing.assert_allclose(approach.probs, q_u, rtol=0, atol=1e-10)
            goal = q_u @ targets
            np.testing.assert_allclose(controller.arm.ee_goal.setpoint[:3], goal, rtol=0, atol=1e-12)
            np.testing.assert_allclose(controller.goal.goal.ee_position, goal, rtol=0, atol=1e-12)
            assert min(np.linalg.norm(goal - targets, axis=1)) > 0.05     # a true average, not one target
            discrete_ticks.append(tick)
            belief_distances.append([])
            under = 0
            if len(discrete_ticks) == 3:
                break
        else:                                                              # the event-clocked level slept
            np.testing.assert_array_equal(hand.probs, qs_before)
            np.testing.assert_array_equal(approach.probs, q_u_before)
            under = under + 1 if np.linalg.norm(sensed - goal) < THRESHOLD else 0
        belief_distances[-1].append(float(np.linalg.norm(controller.arm.ee.mean[0, :3] - goal)))
    assert len(discrete_ticks) == 3, discrete_ticks
    for distances in belief_distances[:2]:                                 # towards each averaged goal
        assert distances[-1] < THRESHOLD < distances[0] and distances[10] < distances[0]
