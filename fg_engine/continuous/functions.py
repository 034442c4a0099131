"""Generative functions g(x_1, ..., x_k) with their closed-form Jacobians side by side.

A factor `y ~ N(g(x), 1/pi)` holds one of these. Each function takes the 0th-order values of its
inputs (a tuple of 1-D arrays, shapes (d_1,), ..., (d_k,)) and returns its prediction (m,) and, on
request, one Jacobian (m, d_i) per input. The shared finite-difference harness in the tests checks
every subclass.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Sequence

import numpy as np

from fg_engine.replacements import Parameterised
from fg_engine.errors import ShapeError


class GenerativeFunction(Parameterised, ABC):
    """g: (d_1,) x ... x (d_k,) -> (m,), with `jacobians` returning [(m, d_i) for each input].
    Subclasses name the attributes a fused plan may read in `parameters` (Parameterised)."""

    #: input sizes (d_1, ..., d_k) and output size m, fixed at construction
    input_dims: tuple[int, ...] = ()
    output_dim: int = 0

    @abstractmethod
    def __call__(self, *inputs: np.ndarray) -> np.ndarray:
        """The prediction g(inputs), shape (output_dim,)."""

    @abstractmethod
    def jacobians(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """dg/dx_i for every input, shapes (output_dim, input_dims[i])."""

    def evaluate(self, *inputs: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """(g, jacobians) in one call; subclasses override it to share work between the two."""
        return self(*inputs), self.jacobians(*inputs)


class Constant(GenerativeFunction):
    """g() = value: a fixed prior mean or set-point (no inputs)."""

    def __init__(self, value: np.ndarray) -> None:
        self.value = np.asarray(value, dtype=float).reshape(-1)
        self.input_dims, self.output_dim = (), self.value.size

    def __call__(self) -> np.ndarray:
        return self.value

    def jacobians(self) -> list[np.ndarray]:
        return []


class Linear(GenerativeFunction):
    """g(x_1, ..., x_k) = sum_i A_i x_i + b; matrices A_i (m, d_i), offset b (m,)."""

    def __init__(self, matrices: Sequence[np.ndarray], offset: np.ndarray | None = None) -> None:
        self.matrices = [np.atleast_2d(np.asarray(a, dtype=float)) for a in matrices]
        rows = {a.shape[0] for a in self.matrices}
        if len(rows) != 1:
            raise ShapeError(f"Linear: matrices have different row counts {sorted(rows)}")
        self.output_dim = rows.pop()
        self.input_dims = tuple(a.shape[1] for a in self.matrices)
        self.offset = np.zeros(self.output_dim) if offset is None else np.asarray(offset, float).reshape(-1)
        if self.offset.shape != (self.output_dim,):
            raise ShapeError(f"Linear: offset has shape {self.offset.shape}, expected ({self.output_dim},)")

    def __call__(self, *inputs: np.ndarray) -> np.ndarray:
        out = self.offset.copy()
        for a, x in zip(self.matrices, inputs):
            out += a @ x
        return out

    def jacobians(self, *inputs: np.ndarray) -> list[np.ndarray]:
        return list(self.matrices)


class Composite(GenerativeFunction):
    """outer(inner(x), *rest): the chain rule, for a factor that predicts through an intermediate
    quantity that is not itself a belief (e.g. the arm root through the base's next pose)."""

    def __init__(self, outer: GenerativeFunction, inner: GenerativeFunction) -> None:
        if outer.input_dims[0] != inner.output_dim:
            raise ShapeError(f"Composite: inner output {inner.output_dim} != outer first input {outer.input_dims[0]}")
        self.outer, self.inner = outer, inner
        self.n_inner = len(inner.input_dims)
        self.input_dims = inner.input_dims + outer.input_dims[1:]
        self.output_dim = outer.output_dim

    def __call__(self, *inputs: np.ndarray) -> np.ndarray:
        return self.outer(self.inner(*inputs[:self.n_inner]), *inputs[self.n_inner:])

    def jacobians(self, *inputs: np.ndarray) -> list[np.ndarray]:
        return self.evaluate(*inputs)[1]

    def evaluate(self, *inputs: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        middle, inner_jac = self.inner.evaluate(*inputs[:self.n_inner])
        out, outer_jac = self.outer.evaluate(middle, *inputs[self.n_inner:])
        return out, [outer_jac[0] @ j for j in inner_jac] + outer_jac[1:]
