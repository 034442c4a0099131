"""Counted parameter replacements, and the plan's refusal of a parameter that is not counted."""
import numpy as np
import pytest

from fg_engine.continuous import Attractor
from fg_engine.continuous.bound_parameters import BoundParameters
from fg_engine.replacements import Parameterised, replacements
from fg_engine.continuous.precision import Precision
from fg_engine.errors import ModelError


def test_assigning_a_listed_parameter_counts_and_other_attributes_do_not():
    force = Attractor(3, gain=1.0)
    before = replacements()
    force.gain = 2.0
    force.setpoint = np.ones(3)
    assert replacements() == before + 2
    force.setpoint[:] = 5.0                       # in place: a bound view sees it, nothing to count
    force.scratch = 1                             # not a parameter
    assert replacements() == before + 2
    precision = Precision(1.0, 3)
    precision.value = np.full(3, 4.0)
    assert replacements() == before + 3 + 2       # the constructor's value and diagonal, then value


def test_a_plan_refuses_to_bind_an_attribute_its_owner_does_not_count():
    class Uncounted(Parameterised):
        parameters = frozenset({"offset"})

        def __init__(self):
            self.offset, self.axis = np.zeros(3), np.ones(3)

    bound, owner = BoundParameters(), Uncounted()
    bound.bind(owner, "offset", np.zeros(3))
    with pytest.raises(ModelError, match=r"Uncounted does not count \['axis'\]"):
        bound.bind(owner, "axis", np.zeros(3))
