"""The lowering registry: a factor kind (class, refined by its parts' classes) -> its lowering."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine import Categorical, Factor
from fg_engine.defaults import default_lowerings
from fg_engine.discrete.factors import StatePrior, TableFactor, TransitionStep
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.discrete.lowering import LogTableLowering, PlannerLowering
from fg_engine.lowering import Lowering, Lowerings


class Part:
    pass


class SpecialPart(Part):
    pass


class WithPart(Factor):
    def __init__(self, part: object) -> None:
        super().__init__("f", ())
        self.part = part

    def energy(self) -> float:
        return 0.0

    def lowering_parts(self) -> tuple[object, ...]:
        return (self.part,)


class Plain(Lowering):
    pass


class Refined(Lowering):
    pass


def test_the_most_refined_registered_kind_wins() -> None:
    plain, refined = Plain(), Refined()
    lowerings = Lowerings().register(WithPart, plain).register(WithPart, refined, parts=(SpecialPart,))
    assert lowerings.find(WithPart(SpecialPart())) is refined
    assert lowerings.find(WithPart(Part())) is plain
    assert Lowerings().register(WithPart, refined, parts=(SpecialPart,)).find(WithPart(Part())) is None


def test_subclasses_inherit_a_lowering_and_split_keeps_the_order() -> None:
    x = Categorical("x", states=("a", "b"))
    prior, step = StatePrior("D", x, np.array([0.5, 0.5])), TransitionStep("B", x, (), np.array([0.3, 0.7]))
    likelihood = Likelihood("A", "o", (x,), np.eye(2))
    lowerings = default_lowerings()
    assert isinstance(lowerings.find(prior), LogTableLowering)
    lowered, general = Lowerings().register(TableFactor, LogTableLowering()).split([prior, step, likelihood],
                                                                                 PlannerLowering)
    assert lowered == [] and general == [prior, step, likelihood]
    lowered, general = lowerings.split([likelihood, WithPart(Part()), prior], LogTableLowering)
    assert [f for f, _ in lowered] == [likelihood, prior] and [f.name for f in general] == ["f"]


def test_register_refuses_what_is_not_a_factor_kind_or_a_lowering() -> None:
    with pytest.raises(TypeError):
        Lowerings().register(int, Plain())
    with pytest.raises(TypeError):
        Lowerings().register(WithPart, object())
