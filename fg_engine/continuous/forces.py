"""Attractors and repulsors: the forces that make up a dynamics factor's f.

Attractor: f_a = k (mu* - x) with mu* = N [x; s_1; ...] + n* (N ties x to itself or to other
variables, n* a fixed set-point). Components where N keeps x as it is feel no pull. With a
`max_speed` v the pull saturates: f = u min(1, v / |u|), u = k w * (mu* - x) (w per-component
weights, default 1: one attractor can pull position and orientation at their own gains), so that a far goal drags
the belief at most at speed v (and repulsors near an obstacle can outweigh it).
LimitRepulsor: per component, f = k zeta (1/gamma - 1/|e|) when |e| < gamma, e = limit - x,
zeta = -1 at a lower and +1 at an upper limit (so the force points away from the limit).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from fg_engine.errors import ModelError, ShapeError
from fg_engine.continuous.dynamics import Force


class Attractor(Force):
    """f = gain (N z + setpoint - x), z = concat(x, sources); N (dim, sum of input dims).

    `gain`, `setpoint` and `weights` (dim,) may be changed between ticks (goals switch, links write
    mu*). Default N = 0 (a fixed set-point). `mask` (dim,) restricts the pull to some components
    (the others get N = identity and no set-point, i.e. no pull); `weights` scale each component's
    pull (f = gain * weights * (mu* - x), before saturation).
    """

    parameters = frozenset({"gain", "max_speed", "setpoint", "mask", "weights", "coupling"})

    def __init__(self, dim: int, gain: float, setpoint: np.ndarray | None = None,
                 coupling: np.ndarray | None = None, source_dims: Sequence[int] = (),
                 mask: np.ndarray | None = None, max_speed: float = np.inf) -> None:
        self.max_speed = float(max_speed)
        self.input_dims = (dim, *source_dims)
        self.output_dim = dim
        total = sum(self.input_dims)
        self.gain = float(gain)
        self.setpoint = np.zeros(dim) if setpoint is None else np.asarray(setpoint, float).reshape(-1).copy()
        coupling = np.zeros((dim, total)) if coupling is None else np.asarray(coupling, float)
        if coupling.shape != (dim, total) or self.setpoint.shape != (dim,):
            raise ShapeError(f"Attractor: N must be ({dim}, {total}) and n* ({dim},)")
        self.mask = np.ones(dim, bool) if mask is None else np.asarray(mask, bool)
        if self.mask.shape != (dim,):
            raise ShapeError(f"Attractor: mask must have shape ({dim},)")
        # Unpulled components: N picks x itself, so mu* - x = 0 there.
        coupling = coupling.copy()
        coupling[~self.mask] = 0.0
        coupling[~self.mask, np.flatnonzero(~self.mask)] = 1.0
        self.coupling = coupling
        self.weights = np.ones(dim)
        self._splits = np.cumsum(self.input_dims)[:-1]

    @property
    def active(self) -> bool:
        return self.gain != 0.0 and bool(np.any(self.weights != 0.0))

    @property
    def component_gains(self) -> np.ndarray:
        """mask * weights (dim,): the per-component factor of the gain (what a fused plan reads)."""
        return self.mask * self.weights

    def goal(self, *inputs: np.ndarray) -> np.ndarray:
        """mu* = N z + n* (n* only on the pulled components)."""
        return self.coupling @ np.concatenate(inputs) + np.where(self.mask, self.setpoint, 0.0)

    def __call__(self, *inputs: np.ndarray) -> np.ndarray:
        return self.evaluate(*inputs)[0]

    def jacobians(self, *inputs: np.ndarray) -> list[np.ndarray]:
        return self.evaluate(*inputs)[1]

    def evaluate(self, *inputs: np.ndarray):
        scale = self.gain * self.weights
        pull = scale * (self.goal(*inputs) - inputs[0])                      # u
        d_pull = scale[:, None] * self.coupling                               # du/dz
        d_pull[:, :self.output_dim] -= np.diag(scale)
        norm = float(np.linalg.norm(pull))
        if norm > self.max_speed:
            unit = pull / norm
            d_pull = (self.max_speed / norm) * (np.eye(self.output_dim) - np.outer(unit, unit)) @ d_pull
            pull = self.max_speed * unit
        return pull, np.split(d_pull, self._splits, axis=1)


class LimitRepulsor(Force):
    """Pushes each component of x away from its bounds `lower`, `upper` (dim,) within `gamma`."""

    parameters = frozenset({"gain", "gamma", "lower", "upper"})

    def __init__(self, lower: np.ndarray, upper: np.ndarray, gain: float, gamma: float) -> None:
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise ShapeError("LimitRepulsor: lower and upper must be 1-D of one shape")
        if gamma <= 0:
            raise ModelError(f"LimitRepulsor: gamma must be > 0, got {gamma}")
        self.gain, self.gamma = float(gain), float(gamma)
        self.input_dims, self.output_dim = (self.lower.size,), self.lower.size

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        value = np.zeros_like(x)
        slope = np.zeros_like(x)
        for limit, zeta in ((self.lower, -1.0), (self.upper, 1.0)):
            distance = np.abs(limit - x)
            near = np.isfinite(limit) & (distance < self.gamma)
            d = np.maximum(distance[near], 1e-9)
            value[near] += self.gain * zeta * (1.0 / self.gamma - 1.0 / d)
            # d|e|/dx = -sign(limit - x); d(-1/|e|)/dx = (1/|e|^2) d|e|/dx
            slope[near] += self.gain * zeta * (-np.sign(limit[near] - x[near])) / d ** 2
        return value, [np.diag(slope)]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.evaluate(x)[0]

    def jacobians(self, x: np.ndarray) -> list[np.ndarray]:
        return self.evaluate(x)[1]


class Rest(Force):
    """f = 0: the variable is expected to stay put (a prior that damps its velocity belief)."""

    def __init__(self, dim: int) -> None:
        self.input_dims, self.output_dim = (dim,), dim

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(self.output_dim)

    def jacobians(self, x: np.ndarray) -> list[np.ndarray]:
        return [np.zeros((self.output_dim, self.output_dim))]
