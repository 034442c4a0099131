"""Malformed declarations: each raises its ModelError subclass with a message naming the bad node.

Every case starts from a well-formed two-level model (`base`) and adds one wrong declaration.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import pytest

from fg_engine import Model
from fg_engine.errors import (CyclicHierarchyError, DuplicateNameError, InvalidEntryError, ModelError,
                              NormalisationError, ShapeError, UndeclaredControlError, UnknownNameError)

EYE3 = np.eye(3)
B_MOVE = np.stack([np.roll(EYE3, k, axis=0) for k in range(2)], axis=-1)  # (3, 3, 2)


def base() -> Model:
    m = Model("base")
    with m.level("upper", clock="event"):
        goal = m.categorical("goal", ["a", "b"])
        pick = m.control("pick", ["go_a", "go_b"])
        m.transition(goal, given=(goal,), by=pick, table=np.stack([np.eye(2)] * 2, axis=-1))
        m.likelihood("report", of=goal, table=np.eye(2))
    with m.level("lower", parent="upper"):
        pos = m.categorical("pos", ["x", "y", "z"])
        move = m.control("move", ["stay", "step"])
        m.transition(pos, given=(pos,), by=move, table=B_MOVE)
    return m


def in_lower(declare: Callable[[Model], object]) -> Callable[[Model], object]:
    """Run `declare(m)` inside a re-opened block of a level with a fresh name (levels close once)."""
    def run(m: Model) -> object:
        with m.level("extra", parent="lower"):
            m.categorical("w", ["p", "q", "r"])
            m.control("go", ["stay", "step"])
            return declare(m)
    return run


CASES = [
    # --- shape mismatches
    ("likelihood with the wrong number of columns", ShapeError, "seen",
     in_lower(lambda m: m.likelihood("seen", of="w", table=np.full((2, 2), 0.5)))),
    ("likelihood over one state given a 3-D table", ShapeError, "seen2",
     in_lower(lambda m: m.likelihood("seen2", of="w", table=np.full((2, 3, 3), 0.5)))),
    ("transition missing the control axis", ShapeError, "w",
     in_lower(lambda m: m.transition("w", given=("w",), by="go", table=EYE3))),
    ("prior of the wrong length", ShapeError, "w",
     in_lower(lambda m: m.prior("w", [0.5, 0.5]))),
    ("preference of the wrong length", ShapeError, "o",
     in_lower(lambda m: (m.likelihood("o", of="w", table=EYE3), m.preference("o", log_c=[0.0, 1.0])))),
    ("link table of the wrong shape", ShapeError, "pick",
     lambda m: m.link_prior("pick", "pos", np.full((3, 3), 1 / 3))),
    ("outcome names that do not match the table", ShapeError, "named",
     in_lower(lambda m: m.likelihood("named", of="w", table=EYE3, outcomes=["l", "r"]))),
    # --- columns not summing to 1
    ("likelihood column summing to 0.9", NormalisationError, "blurry",
     in_lower(lambda m: m.likelihood("blurry", of="w", table=EYE3 * 0.9))),
    ("transition column summing to 2", NormalisationError, "w",
     in_lower(lambda m: m.transition("w", given=("w",), by="go", table=B_MOVE * 2))),
    ("prior summing to 1.5", NormalisationError, "w",
     in_lower(lambda m: m.prior("w", [0.5, 0.5, 0.5]))),
    ("link column summing to 0.5", NormalisationError, "pick",
     lambda m: m.link_prior("pick", "pos", np.full((3, 2), 1 / 6))),
    ("policy prior not a distribution", NormalisationError, "planner[extra]",
     in_lower(lambda m: (m.transition("w", given=("w",), by="go", table=B_MOVE),
                         m.planner(policy_len=1, policy_prior=[1.0, 1.0])))),
    # --- negative, NaN or infinite entries
    ("negative likelihood entry", InvalidEntryError, "neg",
     in_lower(lambda m: m.likelihood("neg", of="w", table=[[1.5, 0, 0], [-0.5, 1, 0], [0, 0, 1]]))),
    ("NaN in a transition", InvalidEntryError, "w",
     in_lower(lambda m: m.transition("w", given=("w",), by="go", table=np.where(B_MOVE == 1, np.nan, 0)))),
    ("NaN in a preference", InvalidEntryError, "o",
     in_lower(lambda m: (m.likelihood("o", of="w", table=EYE3), m.preference("o", log_c=[0, np.nan, 1])))),
    ("infinite prior entry", InvalidEntryError, "w",
     in_lower(lambda m: m.prior("w", [np.inf, 0, 0]))),
    ("non-numeric table", InvalidEntryError, "txt",
     in_lower(lambda m: m.likelihood("txt", of="w", table=[["a", "b", "c"]] * 3))),
    # --- unknown or duplicate names
    ("likelihood of an undeclared state", UnknownNameError, "ghost",
     in_lower(lambda m: m.likelihood("seen", of="ghost", table=EYE3))),
    ("preference for a modality without likelihood", UnknownNameError, "smell",
     in_lower(lambda m: m.preference("smell", log_c=[0, 0, 1]))),
    ("state declared twice", DuplicateNameError, "w",
     in_lower(lambda m: m.categorical("w", 2))),
    ("repeated state names", DuplicateNameError, "twin",
     in_lower(lambda m: m.categorical("twin", ["same", "same"]))),
    ("modality declared twice", DuplicateNameError, "o",
     in_lower(lambda m: (m.likelihood("o", of="w", table=EYE3), m.likelihood("o", of="w", table=EYE3)))),
    ("level declared twice", DuplicateNameError, "lower",
     lambda m: m.level("lower").__enter__()),
    ("level with an unknown parent", UnknownNameError, "nowhere",
     lambda m: m.level("side", parent="nowhere").__enter__()),
    # --- a control referenced but not declared
    ("transition by an undeclared control", UndeclaredControlError, "jump",
     in_lower(lambda m: m.transition("w", given=("w",), by="jump", table=B_MOVE))),
    ("link from a state used as a control", UndeclaredControlError, "pos",
     lambda m: m.link_prior("pos", "goal", np.full((2, 3), 0.5))),
    # --- a link that would make the hierarchy cyclic
    ("link from the lower level back up", CyclicHierarchyError, "move->goal",
     lambda m: m.link_prior("move", "goal", np.full((2, 2), 0.5))),
    ("link from a level to itself", CyclicHierarchyError, "pick->goal",
     lambda m: m.link_prior("pick", "goal", np.full((2, 2), 0.5))),
    # --- other misuse that must not surface later as an IndexError or NaN
    ("a state from another level", ModelError, "pos",
     in_lower(lambda m: m.transition("w", given=("w", "pos"), by="go", table=np.ones((3, 3, 3, 2)) / 3))),
    ("a control that drives nothing", ModelError, "go",
     in_lower(lambda m: None)),
]


@pytest.mark.parametrize("label, error, names, declare", CASES, ids=[c[0] for c in CASES])
def test_malformed_declaration(label: str, error: type, names: str, declare: Callable) -> None:
    m = base()
    with pytest.raises(error) as info:
        declare(m)
    assert names in str(info.value), f"{label}: message {str(info.value)!r} does not name {names!r}"


def test_table_covers_every_category() -> None:
    kinds = {c[1] for c in CASES}
    assert len(CASES) >= 20
    assert {ShapeError, NormalisationError, InvalidEntryError, UnknownNameError, DuplicateNameError,
            UndeclaredControlError, CyclicHierarchyError} <= kinds


def test_well_formed_base_declares_without_error() -> None:
    graph = base().build()
    assert set(graph.levels) == {"upper", "lower"}
