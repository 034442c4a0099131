"""One goal set per controller: what the level above asks the continuous controller to achieve.

A `GoalSet` is plain data. Every term is optional (None, or NaN entries for free joints) and has its
own gain, so one set can say "end effector here, base anywhere", "base here facing the goal" or
"arm in this configuration, then grasp". The controller declaration owns a writable goal-set target;
a link from a categorical control of the level above writes the Bayesian model average
`mu* = sum_k q(u=k) mu*_k` over a table of goal sets (`average_goal_sets`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import repeat

import numpy as np

from fg_engine.angles import wrap
from fg_engine.finite import all_finite
from models import quaternion

ARM_JOINTS = 7


class GoalSetError(ValueError):
    """A goal set or a goal-set table has a malformed term; the message names it."""


def _vector_or_none(term: str, value, size: int, allow_nan: bool = False) -> np.ndarray | None:
    if value is None:
        return None
    array = np.array(value, dtype=float).reshape(-1)
    if array.shape != (size,):
        raise GoalSetError(f"goal term {term!r} needs shape ({size},), got {np.shape(value)}")
    if any(map(math.isinf, array.tolist())) if allow_nan else not all_finite(array):   # a few floats: Python's checks
        raise GoalSetError(f"goal term {term!r} has non-finite entries: {array}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class GoalGains:
    """Attractor gain per goal term (1/s: the error's decay rate under the attractor alone)."""

    ee: float = 2.0
    ee_orientation: float = 1.0
    base: float = 1.0
    heading: float = 0.5          # 1/s: a half-turn error asks 1.5 rad/s, the action's bound
    joints: float = 1.0

    def __post_init__(self):
        for name in ("ee", "ee_orientation", "base", "heading", "joints"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise GoalSetError(f"goal gain {name!r} must be finite and >= 0, got {value}")

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        """Gains in field order."""
        return self.ee, self.ee_orientation, self.base, self.heading, self.joints

    def as_array(self) -> np.ndarray:
        """Gains in field order, shape (5,)."""
        return np.array(self.as_tuple())


DEFAULT_GAINS = GoalGains()


@dataclass(frozen=True)
class GoalSet:
    """The controller's goals; None means "no goal on this term".

    ee_position (3,) world frame; ee_orientation (4,) unit quaternion w-x-y-z (world frame);
    base_position (2,) world x, y; base_heading float (rad, wrapped to (-pi, pi]); face_goal: the
    heading goal is the direction from the base to `base_position` (ignored without one; exclusive
    with `base_heading`); joints (7,) arm angles, NaN entries are free joints; gripper: +1 grasp,
    -1 release, 0 keep (values in [-1, 1]; averages of commands are fractions); gains: `GoalGains`;
    tolerance: every term's goal-reached tolerance times this (> 0; a waypoint of the hand that the
    next step refines needs no precision: it would spend seconds on the last centimetres).
    """

    ee_position: np.ndarray | None = None
    ee_orientation: np.ndarray | None = None
    base_position: np.ndarray | None = None
    base_heading: float | None = None
    face_goal: bool = False
    joints: np.ndarray | None = None
    gripper: float = 0.0
    gains: GoalGains = DEFAULT_GAINS             # frozen: one shared instance
    tolerance: float = 1.0

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "ee_position", _vector_or_none("ee_position", self.ee_position, 3))
        orientation = _vector_or_none("ee_orientation", self.ee_orientation, 4)
        if orientation is not None:
            norm = float(np.linalg.norm(orientation))
            if norm < 1e-9:
                raise GoalSetError("goal term 'ee_orientation' is a zero quaternion")
            orientation = quaternion.normalize(orientation)
            orientation.setflags(write=False)
        set_(self, "ee_orientation", orientation)
        set_(self, "base_position", _vector_or_none("base_position", self.base_position, 2))
        if self.base_heading is not None:
            heading = float(self.base_heading)
            if not math.isfinite(heading):
                raise GoalSetError(f"goal term 'base_heading' must be finite, got {heading}")
            set_(self, "base_heading", float(wrap(heading)))
        if self.face_goal and self.base_heading is not None:
            raise GoalSetError("goal terms 'face_goal' and 'base_heading' exclude each other")
        set_(self, "joints", _vector_or_none("joints", self.joints, ARM_JOINTS, allow_nan=True))
        gripper = float(self.gripper)
        if not (-1.0 <= gripper <= 1.0):
            raise GoalSetError(f"goal term 'gripper' must lie in [-1, 1], got {gripper}")
        set_(self, "gripper", gripper)
        if not isinstance(self.gains, GoalGains):
            raise GoalSetError(f"goal term 'gains' must be a GoalGains, got {type(self.gains).__name__}")
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise GoalSetError(f"goal tolerance scale must be finite and > 0, got {self.tolerance}")
        set_(self, "tolerance", float(self.tolerance))

    @property
    def has_heading_goal(self) -> bool:
        """True when the set constrains the base heading (given, or facing a base position)."""
        return self.base_heading is not None or (self.face_goal and self.base_position is not None)


def _weights(weights, count: int) -> np.ndarray:
    q = np.asarray(weights, dtype=float)
    if q.shape != (count,):
        raise GoalSetError(f"goal-set weights need shape ({count},), got {q.shape}")
    total = q.sum()              # inf or NaN when an entry is; > 0 unless all are zero (or some negative)
    if not (math.isfinite(total) and total > 0) or q.min() < 0:
        raise GoalSetError(f"goal-set weights must be finite, >= 0 and not all zero, got {q}")
    return q / total


#: a term of the averaged goal exists when the rows that define it carry at least this much belief
MAJORITY = 0.5


class _TableRows:
    """A goal-set table's terms stacked row by row, once per table (a level's belief over a table
    moves for many ticks while the table stays). rows: the GoalSets, kept so that their ids, the
    cache key, are not reused while the entry lives. A term's stack holds zeros where a row lacks it."""

    def __init__(self, rows: tuple) -> None:
        self.rows = rows
        self.present = np.array([[g.ee_position is not None, g.ee_orientation is not None, g.base_position is not None,
                                  g.has_heading_goal, g.joints is not None] for g in rows], dtype=float)
        # each row's gains where it has the term, else 0 (q * this is q * present * gains exactly:
        # present is 0 or 1, gains finite and >= 0)
        self.present_gains = self.present * np.stack([g.gains.as_array() for g in rows])
        self.ee_position = self._stack([g.ee_position for g in rows], 3)
        self.base_position = self._stack([g.base_position for g in rows], 2)
        self.joints = self._stack([g.joints for g in rows], ARM_JOINTS)
        fixed = ~np.isnan(self.joints[1])
        self.joints_fixed = (fixed, np.where(fixed, self.joints[1], 0.0))    # which rows fix each joint, NaN as 0
        self.has_heading = np.array([g.base_heading is not None for g in rows])
        self.heading = np.array([0.0 if g.base_heading is None else g.base_heading for g in rows])
        self.face_goal = np.array([g.face_goal for g in rows])
        self.gripper = np.array([g.gripper for g in rows])
        self.oriented = [k for k, g in enumerate(rows) if g.ee_orientation is not None]
        self.orientations = np.array([rows[k].ee_orientation for k in self.oriented]).reshape(-1, 4)
        self.tolerance = np.array([g.tolerance for g in rows])

    @staticmethod
    def _stack(values: list, size: int) -> tuple[np.ndarray, np.ndarray]:
        """(mask (k,) of the rows that have the term, the values (m, size) of those m rows)."""
        mask = np.array([v is not None for v in values])
        present = [v for v in values if v is not None]
        return mask, np.stack(present) if present else np.zeros((0, size))


_TABLES: dict[tuple[int, ...], _TableRows] = {}
_TABLES_KEPT = 8


def _table_rows(table: list[GoalSet]) -> _TableRows:
    key = tuple(map(id, table))
    rows = _TABLES.get(key)
    if rows is None:
        if len(_TABLES) >= _TABLES_KEPT:
            del _TABLES[next(iter(_TABLES))]           # the oldest entry
        rows = _TABLES[key] = _TableRows(tuple(table))
    return rows


def _mean_of_present(term: tuple[np.ndarray, np.ndarray], q: np.ndarray) -> np.ndarray | None:
    """Weighted mean over the table rows that define the term (weights renormalised); None unless
    those rows carry at least MAJORITY of the belief (a goal that improbable states hold is none).
    term: (mask, values of the rows in mask) of `_TableRows._stack`; q (k,) > 0."""
    mask, values = term
    if not len(values):
        return None
    w = q[mask]
    if sum(w.tolist()) < MAJORITY:
        return None
    return (w[:, None] * values).sum(0) / w.sum()


def circular_mean(angles: np.ndarray, weights: np.ndarray) -> float:
    """atan2(sum w sin, sum w cos): the weighted mean direction of (k,) angles (rad)."""
    return float(np.arctan2(weights @ np.sin(angles), weights @ np.cos(angles)))


def _quaternion_mean(rows: _TableRows, q: np.ndarray) -> np.ndarray | None:
    """Sign-aligned weighted mean, renormalised: q and -q are the same rotation (each row flipped
    to the side of the first one with weight, then summed row after row)."""
    weights = q[rows.oriented]
    carrying = weights > 0
    if not carrying.any() or sum(weights[carrying].tolist()) < MAJORITY:
        return None
    quats, weights = rows.orientations[carrying], weights[carrying]
    signs = np.where(quats @ quats[0] >= 0, 1.0, -1.0)
    return quaternion.normalize((weights[:, None] * (signs[:, None] * quats)).sum(0))


def _joint_mean(rows: _TableRows, q: np.ndarray) -> np.ndarray | None:
    """Per joint: weighted mean over the rows that fix it; NaN (free) where the rows that fix it
    carry less than half the weight (the joints share one gain, so a joint only improbable rows
    fix must not be held at full gain). q (k,) > 0."""
    mask, joints = rows.joints
    if not len(joints):
        return None
    fixed, zeroed = rows.joints_fixed
    w = q[mask][:, None]
    total = (w * fixed).sum(0)
    mean = (w * zeroed).sum(0)
    return np.where(total >= MAJORITY, mean / np.where(total > 0, total, 1.0), np.nan)   # never 0 / 0


def average_goal_sets(table: list[GoalSet], weights) -> GoalSet:
    """Bayesian model average of a table of k goal sets under weights q (k,) (normalised here).

    Vector terms: mu* = sum_k q_k mu*_k over the rows that define the term (weights renormalised
    over those rows; None unless they carry at least MAJORITY of the belief: the goal of states
    the level barely believes in is no goal, and it would keep goal-reached from ever firing), so
    when every row defines a term the result is exactly q @ table. Gains: per term sum_k q_k gain_k
    over the rows that define it (the averaged attractor sum_k q_k k_k (mu*_k - mu) is
    (sum q_k k_k)(mean mu* - mu)), so a term that only improbable rows define pulls with a
    negligible gain. Headings: circular mean of the explicit headings; face_goal holds when rows
    with face_goal carry more than half the weight (then no explicit heading). Orientation:
    sign-aligned normalised mean. Joints: per joint over the rows that fix it (NaN = free).
    Gripper and tolerance: q @ values. When one row holds all the weight, that row itself is returned.
    """
    if not table:
        raise GoalSetError("goal-set table is empty")
    if not all(map(isinstance, table, repeat(GoalSet))):          # one C-level pass; the culprit named below
        k, goal = next((k, g) for k, g in enumerate(table) if not isinstance(g, GoalSet))
        raise GoalSetError(f"goal-set table row {k} is a {type(goal).__name__}, not a GoalSet")
    q = _weights(weights, len(table))
    nonzero = np.flatnonzero(q)
    if len(nonzero) == 1:                   # one state holds all the belief: its goal, as it is
        return table[int(nonzero[0])]
    if len(nonzero) < len(q):               # rows of zero weight add exactly nothing
        table, q = [table[k] for k in nonzero], q[nonzero]
    rows = _table_rows(table)
    headed = q[rows.has_heading]
    face_goal = sum(q[rows.face_goal].tolist()) > MAJORITY
    heading = None
    if len(headed) and sum(headed.tolist()) >= MAJORITY and not face_goal:
        heading = circular_mean(rows.heading[rows.has_heading], headed)
    return GoalSet(
        ee_position=_mean_of_present(rows.ee_position, q),
        ee_orientation=_quaternion_mean(rows, q),
        base_position=_mean_of_present(rows.base_position, q),
        base_heading=heading,
        face_goal=face_goal,
        joints=_joint_mean(rows, q),
        gripper=min(max(float(q @ rows.gripper), -1.0), 1.0),   # np.clip's answer: rounding may pass 1
        gains=GoalGains(*(q[:, None] * rows.present_gains).sum(0)),
        tolerance=float(q @ rows.tolerance),
    )
