"""Continuous variables beyond the core Gaussian: constrained beliefs and action variables.

A `Constrained` Gaussian is projected back onto its admissible set after every gradient step (unit
quaternions, wrapped angles, bounded actions). An `Action` is the command sent to the world; the
`ActionFlow` rule updates it by the negative gradient of the proprioceptive free energy only.
"""
from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field

import numpy as np

from fg_engine.angles import wrap
from fg_engine.errors import ModelError, ShapeError
from fg_engine.variables import Gaussian


class Constrained(Gaussian):
    """A Gaussian whose mean (order, dim) lives on a constraint set."""

    @abstractmethod
    def project(self) -> None:
        """Move `mean` (in place) back onto the constraint set."""

    def compiled_projection(self) -> tuple[tuple[tuple[int, int], ...], tuple[int, ...]] | None:
        """The same projection for compiled plans: (unit-norm blocks (start, size), wrapped
        components) of row 0; None (the default) makes a plan call `project()` instead."""
        return None


@dataclass(eq=False)
class Action(Constrained):
    """Action variable a (dim,), order 1, kept inside [low, high] (per component, may be +-inf).

    `low`/`high` may be narrowed each tick by whoever owns the actuator (e.g. so that a joint cannot
    cross its limit within one control step).
    """

    low: np.ndarray | None = field(default=None, kw_only=True)
    high: np.ndarray | None = field(default=None, kw_only=True)

    def __setattr__(self, name: str, value) -> None:
        # bounds replaced after construction are checked here: compiled plans read them unchecked
        if name in ("low", "high") and value is not None and "dim" in vars(self):
            value = np.ascontiguousarray(value, dtype=float)
            if value.shape != (self.dim,):
                raise ShapeError(f"action {self.name!r}: {name} must have shape ({self.dim},), got {value.shape}")
        super().__setattr__(name, value)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.order != 1:
            raise ModelError(f"action {self.name!r} must have order 1, got {self.order}")
        self.low = np.full(self.dim, -np.inf) if self.low is None else np.asarray(self.low, float).copy()
        self.high = np.full(self.dim, np.inf) if self.high is None else np.asarray(self.high, float).copy()
        if self.low.shape != (self.dim,) or self.high.shape != (self.dim,) or (self.low > self.high).any():
            raise ModelError(f"action {self.name!r}: bounds must be ({self.dim},) with low <= high")

    def project(self) -> None:
        np.clip(self.mean[0], self.low, self.high, out=self.mean[0])


@dataclass(eq=False)
class AngleBelief(Constrained):
    """Joint angles (dim,) in generalised coordinates; components flagged `periodic` are wrapped
    to (-pi, pi] (joints without limits)."""

    periodic: np.ndarray | None = field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.periodic = np.zeros(self.dim, bool) if self.periodic is None else np.asarray(self.periodic, bool)
        if self.periodic.shape != (self.dim,):
            raise ModelError(f"angle belief {self.name!r}: periodic mask must have shape ({self.dim},)")

    def compiled_projection(self):
        return (), tuple(int(i) for i in np.flatnonzero(self.periodic))

    def project(self) -> None:
        if self.periodic.any():
            row = self.mean[0]
            row[self.periodic] = wrap(row[self.periodic])


@dataclass(eq=False)
class Clamped(Gaussian):
    """A Gaussian known exactly (a delta belief): its mean is set by a `Clamp` observation factor
    and never moved by gradient flow; its neighbours still feel it (e.g. a fixed arm root)."""
