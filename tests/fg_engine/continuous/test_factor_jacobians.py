"""Every engine factor and force against the shared finite-difference harness."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from jacobian_harness import check_factor, check_function  # noqa: E402

from fg_engine import Gaussian  # noqa: E402
from fg_engine.continuous import (Action, Attractor, Composite, DynamicsFactor, GaussianFactor,  # noqa: E402
                                  LimitRepulsor, Linear, Proprioception)
from fg_engine.continuous.functions import GenerativeFunction  # noqa: E402


class Cubic(GenerativeFunction):
    """g(x, y) = [x0^3 + x1 y0, sin(y0)] with its Jacobians (a nonlinear test function)."""

    input_dims, output_dim = (2, 1), 2

    def __call__(self, x, y):
        return np.array([x[0] ** 3 + x[1] * y[0], np.sin(y[0])])

    def jacobians(self, x, y):
        return [np.array([[3 * x[0] ** 2, y[0]], [0.0, 0.0]]), np.array([[x[1]], [np.cos(y[0])]])]


def gaussians(rng, *dims, order=2):
    return [Gaussian(f"v{i}", dim=d, order=order, mean=rng.normal(size=(order, d))) for i, d in enumerate(dims)]


def test_functions_and_forces():
    rng = np.random.default_rng(0)
    check_function(Linear([rng.normal(size=(3, 2)), rng.normal(size=(3, 4))], rng.normal(size=3)),
                   [rng.normal(size=2), rng.normal(size=4)])
    check_function(Cubic(), [rng.normal(size=2), rng.normal(size=1)])
    check_function(Composite(Cubic(), Linear([rng.normal(size=(2, 3))])), [rng.normal(size=3), rng.normal(size=1)])
    attractor = Attractor(4, 1.7, rng.normal(size=4), rng.normal(size=(4, 7)), source_dims=(3,),
                          mask=np.array([True, False, True, True]))
    check_function(attractor, [rng.normal(size=4), rng.normal(size=3)])
    weighted = Attractor(7, 1.3, rng.normal(size=7), max_speed=0.4)      # a goal set's ee attractor:
    weighted.weights[:] = [2.0, 2.0, 2.0, 0.5, 0.5, 0.5, 0.5]            # position and orientation gains
    check_function(weighted, [rng.normal(size=7) * 0.1])
    saturated = Attractor(3, 2.0, rng.normal(size=3) * 5, max_speed=0.3)
    x = rng.normal(size=3)
    check_function(saturated, [x])
    assert np.isclose(np.linalg.norm(saturated(x)), 0.3)
    limits = LimitRepulsor(np.array([-1.0, -np.inf, 0.0]), np.array([1.0, 2.0, 0.5]), gain=0.3, gamma=0.2)
    check_function(limits, [np.array([-0.9, 1.95, 0.41])])


def test_attractor_mask_leaves_other_components_alone():
    force = Attractor(3, 2.0, np.array([1.0, 5.0, -1.0]), mask=np.array([True, False, True]))
    np.testing.assert_allclose(force(np.array([0.0, 0.3, 0.0])), [2.0, 0.0, -2.0])


def test_attractor_weights_scale_each_component_and_zero_weights_switch_it_off():
    force = Attractor(3, 2.0, np.array([1.0, 5.0, -1.0]))
    force.weights[:] = [0.5, 0.0, 3.0]
    np.testing.assert_allclose(force(np.array([0.0, 0.3, 0.0])), [1.0, 0.0, -6.0])
    assert force.active
    force.weights[:] = 0.0
    assert not force.active


def test_limit_repulsor_points_away_from_the_limit():
    force = LimitRepulsor(np.array([-1.0]), np.array([1.0]), gain=1.0, gamma=0.1)
    assert force(np.array([-0.95]))[0] > 0 > force(np.array([0.95]))[0]
    assert force(np.array([0.5]))[0] == 0.0


@pytest.mark.parametrize("weights", [None, [0.5, 2.0]])
def test_gaussian_factor_gradients(weights):
    rng = np.random.default_rng(1)
    y, x, z = gaussians(rng, 2, 2, 1)
    factor = GaussianFactor("f", y, (x, z), Cubic(), np.array([[2.0, 0.3], [0.3, 1.0]]),
                            output_row=1, input_rows=(0, 1))
    if weights is None:
        check_factor(factor)
    else:                                    # kappa-weighted inputs: the inputs get scaled gradients
        factor.weights = np.asarray(weights)
        plain = GaussianFactor("p", y, (x, z), Cubic(), np.array([[2.0, 0.3], [0.3, 1.0]]), output_row=1, input_rows=(0, 1))
        for got, ref, w in zip(factor.gradients()[1:], plain.gradients()[1:], weights):
            np.testing.assert_allclose(got, w * ref)


def test_dynamics_factor_gradients():
    rng = np.random.default_rng(2)
    x, s = gaussians(rng, 3, 2)
    attractor = Attractor(3, 1.3, rng.normal(size=3), rng.normal(size=(3, 5)), source_dims=(2,))
    limits = LimitRepulsor(-np.ones(3), np.ones(3), 0.2, gamma=2.5)
    check_factor(DynamicsFactor("dyn", x, [(attractor, (s,)), (limits, ())], np.array([1.0, 2.0, 0.5])))


def test_proprioception_gradients_with_wrapped_joint():
    rng = np.random.default_rng(3)
    a, b = gaussians(rng, 2, 1)
    action = Action("a", dim=3, mean=rng.normal(size=3))
    factor = Proprioception("p", "joints", (a, b), action, position_precision=[1.0, 2.0, 3.0],
                            velocity_precision=0.5, dt=0.1, periodic=np.array([False, False, True]))
    factor.observe((rng.normal(size=3) + np.array([0, 0, 6.0]), rng.normal(size=3)))
    action.mean[0] += 0.2                    # away from the applied action: s_p(a) moves with it
    check_factor(factor)


def test_replaced_proprioception_arrays_and_action_bounds_are_checked_and_read_by_every_rule():
    from fg_engine.errors import InvalidEntryError, ShapeError
    rng = np.random.default_rng(4)
    a, b = gaussians(rng, 2, 1)
    action = Action("a", dim=3, mean=rng.normal(size=3))
    factor = Proprioception("p", "joints", (a, b), action, position_precision=1.0, velocity_precision=0.5, dt=0.1)
    factor.observe((rng.normal(size=3), rng.normal(size=3)))
    factor.pi = [4.0, 4.0, 4.0, 2.0, 2.0, 2.0]
    eps = factor.error()
    assert factor.linearize().precision.value is factor.pi
    assert factor.energy() == pytest.approx(0.5 * float(eps @ (np.array([4.0, 4, 4, 2, 2, 2]) * eps)))
    with pytest.raises(ShapeError, match="'p'.*shape \\(6,\\)"):
        factor.pi = np.ones(3)
    with pytest.raises(InvalidEntryError, match="'p'"):
        factor.pi = -np.ones(6)
    np.testing.assert_array_equal(factor.pi, [4.0, 4.0, 4.0, 2.0, 2.0, 2.0])      # a refused value changes nothing
    # the other arrays compiled plans read as they are: checked when replaced too
    with pytest.raises(ShapeError, match="'p'.*periodic"):
        factor.periodic = [True, False]
    factor.periodic = [False, False, True]
    assert factor.periodic.dtype == bool and factor._any_periodic
    with pytest.raises(ShapeError, match="'a'.*low"):
        action.low = np.zeros(2)
    action.high = [1, 2, 3]
    assert action.high.dtype == float and action.high.flags.c_contiguous
