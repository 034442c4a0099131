"""The Gaussian-mixture map as a variable of the graph: K components over position and colour.

It holds the prior, the per-component prior locations (set when a component is seeded), the
accumulated sufficient statistics of every point absorbed so far (never the points) and which
components are in use. Its belief is the conjugate posterior `posterior()` (prior + statistics);
`plug_in()` gives the expected-parameter mixture that scikit-learn's `score_samples` also scores.
Memory is O(K), fixed at construction.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fg_engine.errors import ModelError, ShapeError
from fg_engine.exponential.kernels import log_mixture_density
from fg_engine.exponential.posterior import LOG_2PI, MixturePosterior, elbo, posterior
from fg_engine.exponential.prior import DIM, MixturePrior
from fg_engine.exponential.statistics import SufficientStatistics
from fg_engine.variables import Variable


@dataclass(frozen=True, eq=False)
class PlugInMixture:
    """Expected-parameter mixture: weights (K,) = alpha / sum alpha, means (K, 3), covariances
    (K, 3, 3) = Psi_k / nu_k (E[Lambda_k]^-1), colour_means (K, 3), colour_variance tau^-1; counts (K,)
    the points each component has absorbed."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    colour_means: np.ndarray
    colour_variance: float
    counts: np.ndarray

    def log_density_xyz(self, xyz: np.ndarray) -> np.ndarray:
        """ln p(x) of positions (n, 3), colour marginalised, (n,)."""
        xyz = np.ascontiguousarray(np.asarray(xyz, dtype=float)[:, :3])
        return self._log_density(np.hstack([xyz, np.zeros_like(xyz)]), use_colour=False)

    def log_density(self, points: np.ndarray) -> np.ndarray:
        """ln p(x, c) of points (n, 6), (n,)."""
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 6:
            raise ShapeError(f"points must be (n, 6), got {points.shape}")
        return self._log_density(np.ascontiguousarray(points), use_colour=True)

    def _log_density(self, points: np.ndarray, use_colour: bool) -> np.ndarray:
        precisions = np.linalg.inv(self.covariances)
        log_consts = (np.log(np.maximum(self.weights, 1e-300)) - 0.5 * DIM * LOG_2PI
                      - 0.5 * np.linalg.slogdet(self.covariances)[1])
        if use_colour:
            log_consts = log_consts - 0.5 * DIM * (LOG_2PI + np.log(self.colour_variance))
        return log_mixture_density(points, np.ascontiguousarray(self.means), np.ascontiguousarray(precisions),
                                   log_consts, np.ascontiguousarray(self.colour_means), 1.0 / self.colour_variance,
                                   use_colour)


@dataclass(eq=False)
class GaussianMixtureMap(Variable):
    """components: K (fixed capacity); prior: the shared conjugate prior; seed: randomness of the
    re-seeding (an int or a numpy Generator)."""

    components: int = 1000
    prior: MixturePrior = field(default_factory=MixturePrior)
    seed: int | np.random.Generator = 0

    def __post_init__(self) -> None:
        if int(self.components) != self.components or self.components < 1:
            raise ModelError(f"mixture map {self.name!r} needs a positive integer number of components, "
                             f"got {self.components!r}")
        if not isinstance(self.prior, MixturePrior):
            raise ModelError(f"mixture map {self.name!r}: prior must be a MixturePrior, got {type(self.prior).__name__}")
        k = self.components = int(self.components)
        self.rng = np.random.default_rng(self.seed)
        self.stats = SufficientStatistics.zeros(k)
        self.prior_means = np.zeros((k, DIM))
        self.prior_colours = np.full((k, DIM), 0.5)
        #: components in use (seeded and not released)
        self.in_use = np.zeros(k, dtype=bool)
        self.frames = 0
        self._posterior: MixturePosterior | None = None
        #: the last posterior of the accumulated statistics, whose per-component inverses the next one reuses
        self._previous: MixturePosterior | None = None

    # --- belief -------------------------------------------------------------------------------
    def posterior(self, stats: SufficientStatistics | None = None) -> MixturePosterior:
        """q(theta) from the accumulated statistics (or from `stats`, e.g. past + a frame's)."""
        if stats is not None:
            return posterior(self.prior, self.prior_means, self.prior_colours, stats)
        if self._posterior is None:
            q = posterior(self.prior, self.prior_means, self.prior_colours, self.stats)
            self._posterior = self._previous = q.reusing(self._previous)
        return self._posterior

    def elbo(self, stats: SufficientStatistics | None = None, q: MixturePosterior | None = None) -> float:
        """ELBO of the absorbed points (or of `stats`) under q (default: the posterior of those statistics)."""
        stats = self.stats if stats is None else stats
        q = self.posterior(stats if stats is not self.stats else None) if q is None else q
        return elbo(q, self.prior, self.prior_means, self.prior_colours, stats)

    def neg_entropy(self) -> float:
        """The map's whole closed-form free energy, -ELBO (KL of the globals to their prior, minus
        the expected log-likelihood and plus the assignment term of every absorbed point): the points
        live only in these statistics, so the camera ports add no term of their own."""
        return -self.elbo()

    def plug_in(self) -> PlugInMixture:
        q = self.posterior()
        return PlugInMixture(q.alpha / q.alpha.sum(), q.means.copy(), q.scale / q.nu[:, None, None],
                             q.colour_means.copy(), 1.0 / self.prior.colour_precision, self.stats.counts.copy())

    # --- changes (the update rule calls these) -----------------------------------------------
    def seed_components(self, ids: np.ndarray, points: np.ndarray) -> None:
        """Put unused components `ids` (m,) at points (m, 6): their prior locations become the points."""
        self.stats.clear(ids)
        self.prior_means[ids] = points[:, :3]
        self.prior_colours[ids] = points[:, 3:6]
        self.in_use[ids] = True
        self._posterior = None

    def release(self, ids: np.ndarray) -> None:
        """Mark components unused and drop their statistics (re-seeding will reuse them)."""
        self.stats.clear(ids)
        self.in_use[ids] = False
        self._posterior = None

    def absorb(self, frame: SufficientStatistics) -> None:
        """M-step: add a frame's statistics for good."""
        self.stats.add(frame)
        self.frames += 1
        self._posterior = None
