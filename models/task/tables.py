"""Tables of the task POMDP (DESIGN.md section 5) for a TaskStructure.

Transitions, axes (next, own, *parents, skill), each column a distribution (then mixed with
`SkillOdds.leak` of a uniform one):
    robot_at'  | robot_at, skill                  move_to_pick_i -> pick_i (p_move), ...
    object_i'  | object_i, robot_at, hand, doors of its start / goal, skill
                 pick_i: at_start -> held (p_pick) when robot_at = pick_i, hand empty, start door open;
                 place_i: held -> at_goal (p_place) when robot_at = place_i, goal door open
                 (a failed place leaves it held)
    hand'      | hand, robot_at, every door, skill  (the same conditions)
    door_j'    | door_j, robot_at, hand, skill     open_j / close_j (p_door) at one of its targets'
                 stands with the hand empty
Likelihoods (privileged observations and skill outcomes feed these ports): a near-identity
(1 - eps on the diagonal) for robot_at, each object and each door, the holding flag for the hand,
and a deterministic, never-observed access modality per target that starts inside an
articulation (waiting behind a closed door, waiting behind an open one, out), which carries a
preference only.
Preferences C (raw log-preferences, DESIGN.md section 9): object at_start 0, held `held`, at_goal
`goal` (plus `order` * (N - 1 - i), so that ties go to the benchmark's stage order); a door that
must be closed at the end: open -`door`; a target waiting behind an open door: +`access` (so that
a two-step horizon sees why a door is opened; it must exceed `door`, and `held` must exceed
`access` + `door`).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from models.task.structure import ACCESS_OUTCOMES, OBJECT_STATES, TaskStructure


@dataclass(frozen=True)
class SkillOdds:
    """Success probabilities the planner assumes; `leak`: every transition is mixed with this much
    of a uniform one, so that any observed state stays reachable (a dropped object, a door bumped
    shut); the likelihoods' eps must be far smaller for such an observation to win."""

    move: float = 0.95
    pick: float = 0.9
    place: float = 0.9
    door: float = 0.9
    leak: float = 1e-3


def leaky(B: np.ndarray, leak: float) -> np.ndarray:
    """(1 - leak) B + leak / n_next (the columns stay distributions)."""
    return (1.0 - leak) * B + leak / B.shape[0]


@dataclass(frozen=True)
class Preferences:
    """Raw log-preferences (see the module docstring); effort: the policy prior's cost per skill
    other than wait, in utility units: ln E(pi) = -gamma * effort * (number of such skills in pi),
    so that a task that is done waits instead of wandering (it only breaks ties)."""

    held: float = 3.0
    goal: float = 6.0
    door: float = 1.0
    access: float = 1.5
    order: float = 0.01
    effort: float = 0.05


def effort_prior(policies: np.ndarray, wait: int, cost: float) -> np.ndarray:
    """E over policies (P, T, 1): proportional to exp(-cost * count of non-wait skills)."""
    busy = (policies[:, :, 0] != wait).sum(axis=1)
    logits = -cost * busy
    E = np.exp(logits - logits.max())
    return E / E.sum()


def noisy_identity(n: int, eps: float) -> np.ndarray:
    return np.full((n, n), eps / max(n - 1, 1)) + np.eye(n) * (1.0 - eps - eps / max(n - 1, 1)) if n > 1 \
        else np.ones((1, 1))


def robot_transition(ts: TaskStructure, odds: SkillOdds) -> np.ndarray:
    robot, skills = ts.robot_states, ts.skills
    B = np.zeros((len(robot), len(robot), len(skills)))
    for u, skill in enumerate(skills):
        B[:, :, u] = np.eye(len(robot))
        if skill.startswith("move_to_"):
            dest = robot.index(skill[len("move_to_"):])
            for r in range(len(robot)):
                if r != dest:
                    B[:, r, u] = 0.0
                    B[dest, r, u], B[r, r, u] = odds.move, 1.0 - odds.move
    return leaky(B, odds.leak)


def object_doors(ts: TaskStructure, i: int) -> tuple[int, ...]:
    """Articulations the transition of object i depends on (its start's, its goal's), no repeats."""
    t = ts.targets[i]
    return tuple(dict.fromkeys(j for j in (t.start_inside, t.goal_inside) if j is not None))


def _door_open(doors: tuple[int, ...], values: tuple[int, ...], j: int | None) -> bool:
    return j is None or values[doors.index(j)] == 1


def object_transition(ts: TaskStructure, i: int, odds: SkillOdds) -> np.ndarray:
    """axes (object_i', object_i, robot_at, hand, *object_doors(i), skill)."""
    robot, hand, skills = ts.robot_states, ts.hand_states, ts.skills
    doors = object_doors(ts, i)
    t = ts.targets[i]
    B = np.zeros((3, 3, len(robot), len(hand)) + (2,) * len(doors) + (len(skills),))
    pick_u, place_u = skills.index(f"pick_{i}"), skills.index(f"place_{i}")
    for o, r, h, *dv in itertools.product(range(3), range(len(robot)), range(len(hand)), *[range(2)] * len(doors)):
        dv = tuple(dv)
        index = (slice(None), o, r, h, *dv)
        for u in range(len(skills)):
            column = np.eye(3)[o]
            if u == pick_u and o == 0 and robot[r] == f"pick_{i}" and h == 0 and _door_open(doors, dv, t.start_inside):
                column = np.array([1.0 - odds.pick, odds.pick, 0.0])
            if u == place_u and o == 1 and robot[r] == f"place_{i}" and _door_open(doors, dv, t.goal_inside):
                column = np.array([0.0, 1.0 - odds.place, odds.place])
            B[index + (u,)] = column
    return leaky(B, odds.leak)


def hand_transition(ts: TaskStructure, odds: SkillOdds) -> np.ndarray:
    """axes (hand', hand, robot_at, *every door, skill)."""
    robot, hand, skills = ts.robot_states, ts.hand_states, ts.skills
    doors = tuple(range(len(ts.articulations)))
    n = len(hand)
    B = np.zeros((n, n, len(robot)) + (2,) * len(doors) + (len(skills),))
    for h, r, *dv in itertools.product(range(n), range(len(robot)), *[range(2)] * len(doors)):
        dv = tuple(dv)
        for u, skill in enumerate(skills):
            column = np.eye(n)[h]
            kind, _, tail = skill.rpartition("_")
            if kind in ("pick", "place"):
                i = int(tail)
                t = ts.targets[i]
                if kind == "pick" and h == 0 and robot[r] == f"pick_{i}" and _door_open(doors, dv, t.start_inside):
                    column = (1.0 - odds.pick) * np.eye(n)[0] + odds.pick * np.eye(n)[1 + i]
                if kind == "place" and h == 1 + i and robot[r] == f"place_{i}" and _door_open(doors, dv, t.goal_inside):
                    column = (1.0 - odds.place) * np.eye(n)[h] + odds.place * np.eye(n)[0]
            B[(slice(None), h, r, *dv, u)] = column
    return leaky(B, odds.leak)


def door_transition(ts: TaskStructure, j: int, odds: SkillOdds) -> np.ndarray:
    """axes (door_j', door_j, robot_at, hand, skill)."""
    robot, hand, skills = ts.robot_states, ts.hand_states, ts.skills
    name = ts.articulations[j].name
    places = ts.places_of(j)
    B = np.zeros((2, 2, len(robot), len(hand), len(skills)))
    for d, r, h in itertools.product(range(2), range(len(robot)), range(len(hand))):
        for u, skill in enumerate(skills):
            column = np.eye(2)[d]
            able = robot[r] in places and h == 0
            if skill == f"open_{name}" and able:
                column = np.array([1.0 - odds.door, odds.door]) if d == 0 else np.eye(2)[1]
            if skill == f"close_{name}" and able:
                column = np.array([odds.door, 1.0 - odds.door]) if d == 1 else np.eye(2)[0]
            B[:, d, r, h, u] = column
    return leaky(B, odds.leak)


def hand_likelihood(ts: TaskStructure, eps: float) -> np.ndarray:
    """A[flag, hand]: the holding flag (empty, holding)."""
    n = len(ts.hand_states)
    A = np.zeros((2, n))
    A[0, 0], A[1, 0] = 1.0 - eps, eps
    A[0, 1:], A[1, 1:] = eps, 1.0 - eps
    return A


def access_likelihood() -> np.ndarray:
    """A[access, object_i, door]: deterministic."""
    A = np.zeros((len(ACCESS_OUTCOMES), len(OBJECT_STATES), 2))
    A[0, 0, 0] = A[1, 0, 1] = 1.0
    A[2, 1:, :] = 1.0
    return A


def object_preference(ts: TaskStructure, i: int, prefs: Preferences) -> np.ndarray:
    bonus = prefs.order * (len(ts.targets) - 1 - i)
    return np.array([0.0, prefs.held + bonus, prefs.goal + bonus])
