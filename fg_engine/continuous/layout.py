"""The state of a continuous level as one flat buffer, and the compiled implicit step over it.

`LevelLayout` copies the means of a level's Gaussian variables (and of the Gaussian neighbours of
its factors) into one flat array X and re-binds each `variable.mean` as a view of its slice, so
packed kernels (fg_engine.continuous.fused_flow) and the general factors read and write the same
numbers: goals, links, events and tests keep using the variables as before. A mean re-bound by
someone else (`Gaussian.set_mean`) is noticed by `check()` and copied back in.

`implicit_update` is GaussNewtonFlow's step on the assembled system (fg_engine.continuous.newton):
(I/h + H - D + lambda I) delta = D mu - g, solved with the plan's static sparse LU, then the
constrained beliefs are projected (unit-norm blocks, wrapped angles).
"""
from __future__ import annotations

from operator import attrgetter, is_

import numpy as np

from fg_engine.angles import wrap_compiled
from fg_engine.compiled import kernel
from fg_engine.continuous.sparse_lu import clear_pattern, sparse_lu_solve
from fg_engine.replacements import replacements
from fg_engine.variables import Gaussian, Variable

_MEAN = attrgetter("mean")


class LevelLayout:
    """X (n,): the means (order, dim) of `variables`, row-major, each re-bound as a view of X."""

    def __init__(self, variables: list[Variable]) -> None:
        self.variables = [v for v in dict.fromkeys(variables) if isinstance(v, Gaussian)]
        self.X = np.zeros(sum(v.mean.size for v in self.variables))
        self._offsets: dict[int, int] = {}
        start = 0
        for v in self.variables:
            self._offsets[id(v)] = start
            start += v.mean.size
        self.views: list[np.ndarray] = []
        self.bind()

    @classmethod
    def of_level(cls, graph, level) -> "LevelLayout":
        """The level's layout, shared by every fused rule of the level (cached per graph version)."""
        def build() -> "LevelLayout":
            variables = list(graph.level_variables(level.name))
            for factor in graph.level_factors(level.name):
                variables.extend(factor.variables)
            return cls(variables)
        return graph.cached(("continuous_layout", level.name), build)

    def bind(self) -> None:
        """Copy every mean into X and re-bind it as a view."""
        self.views = []
        for v in self.variables:
            start = self._offsets[id(v)]
            self.X[start:start + v.mean.size] = np.asarray(v.mean, float).ravel()
            v.mean = self.X[start:start + v.mean.size].reshape(v.order, v.dim)
            self.views.append(v.mean)
        self._seen = replacements()

    def check(self) -> None:
        """Re-bind if some mean was replaced since the last call (e.g. by `set_mean`); nothing to
        compare while no counted attribute (a Gaussian's mean among them) was assigned since then."""
        if self._seen == replacements():
            return
        if not all(map(is_, map(_MEAN, self.variables), self.views)):
            self.bind()
        self._seen = replacements()            # after the re-binds, which count too

    def holds(self, variable: Variable) -> bool:
        return id(variable) in self._offsets

    def offset(self, variable: Variable, row: int = 0) -> int:
        """Index in X of row `row` of `variable`'s mean."""
        return self._offsets[id(variable)] + row * variable.dim


@kernel(prototype="F1 F2 F1 F1 f f I2 I1 I1 I1 I2 I2 I1 I1")
def implicit_update(X, H, g, delta, h, damping, var_rows, lower_ptr, lower_idx, upper_ptr, upper_runs,
                    unit_blocks, wrapped, flat):
    """One linearly implicit step in place on X from the assembled (H (N, N), g (N,)).

    var_rows (R, 5) per updated (variable, row): X offset of the row, dim, its slot, the slot of
    the next row (-1 if that row is not updated), whether a next row exists (its value drifts
    this one). unit_blocks (U, 2): X offset and size of blocks put back on the unit sphere;
    wrapped (W,): X offsets of angles wrapped to (-pi, pi]. H and g are left cleared (H on its
    pattern, flat indices `flat`) for the next step's assembly.
    """
    N = H.shape[0]
    for i in range(N):
        g[i] = -g[i]                       # rhs = D mu - g
    for r in range(var_rows.shape[0]):
        x_off, dim, slot, next_slot, has_next = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2], var_rows[r, 3], \
            var_rows[r, 4]
        for i in range(dim):
            H[slot + i, slot + i] += damping + 1.0 / h
            if next_slot >= 0:
                H[slot + i, next_slot + i] -= 1.0
            if has_next:
                g[slot + i] += X[x_off + dim + i]
    sparse_lu_solve(H, g, delta, lower_ptr, lower_idx, upper_ptr, upper_runs)
    for r in range(var_rows.shape[0]):
        x_off, dim, slot = var_rows[r, 0], var_rows[r, 1], var_rows[r, 2]
        for i in range(dim):
            X[x_off + i] += delta[slot + i]
    for b in range(unit_blocks.shape[0]):
        start, size = unit_blocks[b, 0], unit_blocks[b, 1]
        norm2 = 0.0
        for i in range(size):
            norm2 += X[start + i] * X[start + i]
        norm = max(np.sqrt(norm2), 1e-12)
        for i in range(size):
            X[start + i] /= norm
    for a in wrapped:
        X[a] = wrap_compiled(X[a])
    clear_pattern(H, flat)
    g[:] = 0.0
