"""The one shared finite-difference harness for every closed-form Jacobian and factor gradient.

- check_function(fn, inputs): fn.jacobians(*inputs) and fn.evaluate(*inputs) against central
  differences of fn(*inputs).
- check_factor(factor): factor.gradients() (or .gradient(v)) against central differences of
  factor.energy() in every entry of every neighbour's mean.
`perturb(values)` may re-project a perturbed input (not used by default: the functions are
defined on the ambient space, unit quaternions included).
"""
from __future__ import annotations

import numpy as np

from fg_engine.continuous import ContinuousFactor

STEP = 1e-6


def numeric_jacobians(fn, inputs, step=STEP):
    inputs = [np.asarray(x, float) for x in inputs]
    out = []
    for i, x in enumerate(inputs):
        cols = []
        for k in range(x.size):
            plus = [v.copy() for v in inputs]
            minus = [v.copy() for v in inputs]
            plus[i][k] += step
            minus[i][k] -= step
            cols.append((np.asarray(fn(*plus)) - np.asarray(fn(*minus))) / (2 * step))
        out.append(np.stack(cols, axis=-1) if cols else np.zeros((np.asarray(fn(*inputs)).size, 0)))
    return out


def check_function(fn, inputs, atol=1e-6, rtol=1e-5):
    """Closed-form Jacobians of a GenerativeFunction (or Force) == central differences."""
    inputs = [np.asarray(x, float) for x in inputs]
    value = np.asarray(fn(*inputs))
    assert value.shape == (fn.output_dim,), f"{type(fn).__name__} returns {value.shape}"
    analytic = fn.jacobians(*inputs)
    evaluated_value, evaluated = fn.evaluate(*inputs)
    np.testing.assert_allclose(evaluated_value, value, atol=1e-12)
    numeric = numeric_jacobians(fn, inputs)
    assert len(analytic) == len(numeric) == len(evaluated)
    for i, (a, e, n) in enumerate(zip(analytic, evaluated, numeric)):
        assert a.shape == n.shape, f"{type(fn).__name__} input {i}: Jacobian {a.shape}, expected {n.shape}"
        np.testing.assert_allclose(a, n, atol=atol, rtol=rtol, err_msg=f"{type(fn).__name__} d/dinput{i}")
        np.testing.assert_allclose(e, a, atol=1e-12)


def check_factor(factor, atol=1e-5, rtol=1e-5, step=STEP):
    """factor gradients == central differences of factor.energy() over every neighbour's mean."""
    variables = list(dict.fromkeys(factor.variables))
    if isinstance(factor, ContinuousFactor):
        analytic = {id(v): np.zeros_like(v.mean) for v in variables}
        for v, g in zip(factor.variables, factor.gradients()):
            analytic[id(v)] += g
    else:
        analytic = {id(v): factor.gradient(v) for v in variables}
    for v in variables:
        numeric = np.zeros_like(v.mean)
        for index in np.ndindex(v.mean.shape):
            original = v.mean[index]
            v.mean[index] = original + step
            plus = factor.energy()
            v.mean[index] = original - step
            minus = factor.energy()
            v.mean[index] = original
            numeric[index] = (plus - minus) / (2 * step)
        np.testing.assert_allclose(analytic[id(v)], numeric, atol=atol, rtol=rtol,
                                   err_msg=f"{factor.name}: dF/d{v.name}")
