"""Dynamics factors x' ~ N(f(x, s), 1/pi): the belief's velocity should follow a sum of forces.

eps = x' - f(x, s) with f = sum of the active forces (attractors, repulsors), each a GenerativeFunction of
the variable's value x (and optionally of other variables' values s, e.g. mu* = N mu + n* that
ties one link to another). F = 0.5 eps^T Pi eps, so dF/dx' = Pi eps and
dF/dx = -(df/dx)^T Pi eps, dF/ds = -(df/ds)^T Pi eps.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.replacements import Parameterised
from fg_engine.errors import ModelError, ShapeError
from fg_engine.variables import Gaussian
from fg_engine.continuous.factors import ContinuousFactor, Linearization
from fg_engine.continuous.functions import GenerativeFunction
from fg_engine.continuous.precision import Precision


class Force(GenerativeFunction):
    """A term of f: inputs (x, *sources) -> (dim of x,). `refresh` is called once per tick with the
    current input values (for set-points that follow the beliefs, or obstacle queries)."""

    def refresh(self, *inputs: np.ndarray) -> None:
        """Update per-tick data; the default has none."""

    @property
    def active(self) -> bool:
        """Whether the force exists now (a goal that is set, an obstacle in range)."""
        return True


class DynamicsFactor(Parameterised, ContinuousFactor):
    """x' ~ N(sum_k force_k(x, sources_k), 1/pi) over `variable` (order >= 2) and the union of
    the forces' source variables. forces: list of (Force, sources tuple)."""

    kind = "dynamics"
    parameters = frozenset({"precision"})

    def __init__(self, name: str, variable: Gaussian, forces: Sequence[tuple[Force, Sequence[Gaussian]]],
                 precision, *, level: str = "") -> None:
        if variable.order < 2:
            raise ModelError(f"dynamics factor {name!r} needs {variable.name!r} in generalised coordinates (order >= 2)")
        sources: list[Gaussian] = []
        for _, srcs in forces:
            for s in srcs:
                if s is not variable and all(s is not t for t in sources):
                    sources.append(s)
        super().__init__(name, (variable, *sources), level)
        self.variable = variable
        self.forces = []
        for force, srcs in forces:
            srcs = tuple(srcs)
            expected = (variable.dim,) + tuple(s.dim for s in srcs)
            if tuple(force.input_dims) != expected or force.output_dim != variable.dim:
                raise ShapeError(f"dynamics factor {name!r}: force {type(force).__name__} takes {force.input_dims} "
                                 f"-> {force.output_dim}, expected {expected} -> {variable.dim}")
            index = tuple(1 + sources.index(s) for s in srcs)
            self.forces.append((force, srcs, index))
        self.precision = Precision(precision, variable.dim, name)

    def _inputs(self, srcs) -> list[np.ndarray]:
        return [self.variable.mean[0]] + [s.mean[0] for s in srcs]

    def refresh(self) -> None:
        for force, srcs, _ in self.forces:
            force.refresh(*self._inputs(srcs))

    def flow(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """f(x, s) (dim,) and df/d(value) for each of self.variables, shapes (dim, dim_i)."""
        total = np.zeros(self.variable.dim)
        jacs = [np.zeros((self.variable.dim, v.dim)) for v in self.variables]
        for force, srcs, index in self.forces:
            if not force.active:
                continue
            value, force_jacs = force.evaluate(*self._inputs(srcs))
            total += value
            jacs[0] += force_jacs[0]
            for i, jac in zip(index, force_jacs[1:]):
                jacs[i] += jac
        return total, jacs

    def error(self) -> tuple[np.ndarray, list[np.ndarray]]:
        f, jacs = self.flow()
        return self.variable.mean[1] - f, jacs

    @property
    def active(self) -> bool:
        """With no active force the factor is absent (no "stand still" prior on x')."""
        return any(force.active for force, _, _ in self.forces)

    def energy(self) -> float:
        return 0.5 * self.precision.quadratic(self.error()[0]) if self.active else 0.0

    def linearize(self) -> Linearization | None:
        if not self.active:
            return None
        eps, jacs = self.error()
        blocks = [(0, 1, np.eye(self.variable.dim))] + [(i, 0, -jac) for i, jac in enumerate(jacs)]
        return Linearization(eps, self.precision, blocks)
