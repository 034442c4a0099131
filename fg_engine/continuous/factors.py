"""Gaussian factors y ~ N(g(x), 1/pi) and their observed form.

Energy (up to constants): F = 0.5 eps^T Pi eps with eps = y - g(x). Gradients of F:
dF/dy = Pi eps, dF/dx_i = -(dg/dx_i)^T Pi eps, each placed in the row of the variable's
generalised mean the factor reads (row 0: the value, row 1: the velocity, ...).
"""
from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from fg_engine.replacements import Parameterised
from fg_engine.errors import ModelError, ObservationError, ShapeError
from fg_engine.factor import GradientFactor
from fg_engine.finite import all_finite
from fg_engine.observation import Observed
from fg_engine.variables import Gaussian
from fg_engine.continuous.functions import GenerativeFunction
from fg_engine.continuous.precision import Precision


class Linearization(NamedTuple):
    """A factor's error eps (m,), its precision Pi, and blocks (variable index, row, d eps / d row
    (m, dim)): F ~= 0.5 eps^T Pi eps near the current means."""

    eps: np.ndarray
    precision: Precision
    blocks: list[tuple[int, int, np.ndarray]]


class ContinuousFactor(GradientFactor):
    """A quadratic-error factor F = 0.5 eps^T Pi eps that linearises itself; all gradients at once.

    `linearize()` is the one method subclasses write; `gradients()` follows from it
    (dF/d row = (d eps / d row)^T Pi eps), and Gauss-Newton rules use the blocks directly.
    """

    kind = "gaussian"

    def linearize(self) -> Linearization | None:
        """The error and its Jacobian blocks at the current means (None: no datum, no term)."""
        raise NotImplementedError

    def gradients(self) -> list[np.ndarray]:
        """dF/d mean for every entry of `self.variables`, shapes (order_i, dim_i)."""
        grads = [np.zeros_like(v.mean) for v in self.variables]
        lin = self.linearize()
        if lin is None:
            return grads
        weighted = lin.precision.weigh(lin.eps)
        for index, row, jac in lin.blocks:
            grads[index][row] += jac.T @ weighted
        return grads

    def gradient(self, target: Gaussian) -> np.ndarray:
        total = np.zeros_like(target.mean)
        for variable, grad in zip(self.variables, self.gradients()):
            if variable is target:
                total += grad
        return total

    def refresh(self) -> None:
        """Called once per tick before the gradient steps (factors with per-tick data override it)."""


class GaussianFactor(Parameterised, ContinuousFactor):
    """y ~ N(g(x_1, ..., x_k), 1/pi).

    output: the variable y (row `output_row` of its mean), or None when y is a datum (`datum`).
    inputs: the variables x_i (rows `input_rows[i]`, default 0). weights: optional per-input
    scale of that input's Jacobian block (the whole-body coupling's kappa): the input then feels a
    kappa-weighted gradient; the energy and the output's gradient are unaffected.
    """

    parameters = frozenset({"precision", "function", "weights"})

    def __init__(self, name: str, output: Gaussian | None, inputs: Sequence[Gaussian], function: GenerativeFunction,
                 precision, *, level: str = "", output_row: int = 0, input_rows: Sequence[int] | None = None,
                 datum: np.ndarray | None = None, weights: Sequence[float] | None = None) -> None:
        inputs = tuple(inputs)
        super().__init__(name, ((output,) if output is not None else ()) + inputs, level)
        self.output, self.inputs, self.function = output, inputs, function
        self.output_row = output_row
        self.input_rows = tuple(input_rows) if input_rows is not None else (0,) * len(inputs)
        self.weights = np.ones(len(inputs)) if weights is None else np.asarray(weights, float)
        if len(self.input_rows) != len(inputs) or self.weights.shape != (len(inputs),):
            raise ModelError(f"factor {name!r}: input_rows and weights need one entry per input")
        if tuple(v.dim for v in inputs) != tuple(function.input_dims):
            raise ShapeError(f"factor {name!r}: input dims {[v.dim for v in inputs]} do not match "
                             f"its function's {list(function.input_dims)}")
        if output is not None and output.dim != function.output_dim:
            raise ShapeError(f"factor {name!r}: output {output.name!r} has dim {output.dim}, "
                             f"its function predicts {function.output_dim}")
        for v, row in zip(self.variables, ((output_row,) if output is not None else ()) + self.input_rows):
            if not 0 <= row < v.order:
                raise ModelError(f"factor {name!r} reads row {row} of {v.name!r}, which has order {v.order}")
        self.precision = Precision(precision, function.output_dim, name)
        self.datum = None if datum is None else self._checked(datum)

    def lowering_parts(self) -> tuple[object, ...]:
        """(the generative function,): fused plans lower a Gaussian factor by its function's kind."""
        return (self.function,)

    def _checked(self, value) -> np.ndarray:
        value = np.asarray(value, dtype=float).reshape(-1)
        if value.shape != (self.function.output_dim,) or not all_finite(value):
            raise ObservationError(f"factor {self.name!r}: datum must be {self.function.output_dim} finite numbers")
        return value

    def target(self) -> np.ndarray | None:
        """y: the output's row, or the datum (None if neither is set)."""
        return self.output.mean[self.output_row] if self.output is not None else self.datum

    def error(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """eps = y - g(x) (m,) and the Jacobians dg/dx_i."""
        values = [v.mean[row] for v, row in zip(self.inputs, self.input_rows)]
        prediction, jacobians = self.function.evaluate(*values)
        return self.residual(self.target(), prediction), jacobians

    def residual(self, y: np.ndarray, prediction: np.ndarray) -> np.ndarray:
        """y - g; subclasses with angles or quaternions may wrap it."""
        return y - prediction

    def energy(self) -> float:
        if self.target() is None:
            return 0.0
        eps, _ = self.error()
        return 0.5 * self.precision.quadratic(eps)

    def linearize(self) -> Linearization | None:
        if self.target() is None:
            return None
        eps, jacobians = self.error()
        blocks, offset = [], 0
        if self.output is not None:
            blocks.append((0, self.output_row, np.eye(self.function.output_dim)))
            offset = 1
        for i, (jac, row) in enumerate(zip(jacobians, self.input_rows)):
            blocks.append((offset + i, row, -self.weights[i] * jac))
        return Linearization(eps, self.precision, blocks)


class GaussianObservation(Observed, GaussianFactor):
    """A sensor: datum y fed each tick through `graph.observe(port, y)`, y ~ N(g(x), 1/pi)."""

    kind = "observation"

    def __init__(self, name: str, port: str, inputs: Sequence[Gaussian], function: GenerativeFunction,
                 precision, *, level: str = "", input_rows: Sequence[int] | None = None) -> None:
        GaussianFactor.__init__(self, name, None, inputs, function, precision, level=level, input_rows=input_rows)
        self.port = port

    def observe(self, value) -> None:
        try:
            self.datum = self._checked(value)
        except ObservationError as error:
            raise ObservationError(f"port {self.port!r}: {error}") from None

    @property
    def has_datum(self) -> bool:
        return self.datum is not None


class Clamp(Observed, ContinuousFactor):
    """Binds a `Clamped` variable's value (row 0) to a port: observe(value) writes it; no energy."""

    kind = "observation"

    def __init__(self, name: str, port: str, variable: Gaussian, *, level: str = "") -> None:
        super().__init__(name, (variable,), level)
        self.port, self.variable, self._set = port, variable, False

    def observe(self, value) -> None:
        value = np.asarray(value, dtype=float)
        if value.ndim != 1:                  # (a reshape of a vector costs a third of this call)
            value = value.reshape(-1)
        if value.shape[0] != self.variable.dim or not all_finite(value):
            raise ObservationError(f"port {self.port!r}: expected {self.variable.dim} finite numbers")
        self.variable.mean[0] = value
        self._set = True

    @property
    def has_datum(self) -> bool:
        return self._set

    def energy(self) -> float:
        return 0.0

    def linearize(self) -> Linearization | None:
        return None
