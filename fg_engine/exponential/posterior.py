"""The conjugate posterior of the mixture: natural parameters = prior + sufficient statistics.

With N_k, S_k = sum r x, T_k = sum r x x^T, s_k = sum r c (`SufficientStatistics`):

    alpha_k = alpha0 + N_k                                   Dirichlet
    beta_k = beta0 + N_k,  m_k = (beta0 m0_k + S_k) / beta_k
    nu_k = nu0 + N_k,      Psi_k = Psi0 + T_k + beta0 m0_k m0_k^T - beta_k m_k m_k^T   (W_k = Psi_k^-1)
    lam_k = lam0 + tau N_k, a_k = (lam0 a0_k + tau s_k) / lam_k                        colour mean

and the expectations the E-step needs (Bishop, PRML 10.64-10.66):
E[ln pi_k] = psi(alpha_k) - psi(sum alpha), E[ln|Lambda_k|] = sum_i psi((nu_k + 1 - i) / 2) + D ln 2 - ln|Psi_k|,
E[Lambda_k] = nu_k W_k.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from fg_engine.exponential.prior import DIM, MixturePrior
from fg_engine.exponential.statistics import SufficientStatistics


def digamma(x):
    """scipy.special.digamma, imported on first use (scipy.special costs ~0.2 s at import, which
    every `import fg_engine` paid through the default rules' CAVI module)."""
    from scipy.special import digamma as function
    return function(x)


def gammaln(x):
    """scipy.special.gammaln, imported on first use (see `digamma`)."""
    from scipy.special import gammaln as function
    return function(x)

LOG_2PI = float(np.log(2.0 * np.pi))


@dataclass(frozen=True, eq=False)
class MixturePosterior:
    """Posterior parameters of K components (shapes in the module docstring's notation):
    alpha, beta, nu, colour_mean_precision (lam) (K,); means m, colour_means a (K, 3); scale Psi (K, 3, 3).
    Derived expectations are computed once per posterior (the arrays are not to be changed)."""

    alpha: np.ndarray
    beta: np.ndarray
    means: np.ndarray
    nu: np.ndarray
    scale: np.ndarray
    colour_means: np.ndarray
    colour_mean_precision: np.ndarray

    @cached_property
    def precision_scale(self) -> np.ndarray:
        """W_k = Psi_k^-1, (K, 3, 3)."""
        return np.linalg.inv(self.scale)

    @cached_property
    def expected_precision(self) -> np.ndarray:
        """E[Lambda_k] = nu_k W_k, (K, 3, 3); its inverse is the plug-in covariance Psi_k / nu_k."""
        return self.nu[:, None, None] * self.precision_scale

    @cached_property
    def log_det_scale(self) -> np.ndarray:
        return np.linalg.slogdet(self.scale)[1]

    @cached_property
    def expected_log_det_precision(self) -> np.ndarray:
        """E[ln|Lambda_k|], (K,)."""
        return _expected_log_det(self.nu, self.log_det_scale)

    @cached_property
    def expected_log_weights(self) -> np.ndarray:
        """E[ln pi_k], (K,)."""
        return digamma(self.alpha) - digamma(self.alpha.sum())

    def assignment_constants(self, prior: MixturePrior) -> np.ndarray:
        """rho_nk minus its quadratic terms: E[ln pi] + E[ln N(x)] + E[ln N(c)] without the
        -1/2 (x - m)^T E[Lambda] (x - m) and -tau/2 |c - a|^2 parts, (K,). Kept for the last prior asked."""
        cached = self.__dict__.get("_assignment_constants")
        if cached is not None and cached[0] is prior:
            return cached[1]
        tau = prior.colour_precision
        constants = (self.expected_log_weights
                     + 0.5 * self.expected_log_det_precision - 0.5 * DIM * LOG_2PI - 0.5 * DIM / self.beta
                     + 0.5 * DIM * (np.log(tau) - LOG_2PI) - 0.5 * DIM * tau / self.colour_mean_precision)
        self.__dict__["_assignment_constants"] = (prior, constants)
        return constants

    def reusing(self, previous: "MixturePosterior | None") -> "MixturePosterior":
        """This posterior with its per-component W_k, ln|Psi_k| and E[ln|Lambda_k|] taken from
        `previous` for every component whose Psi_k and nu_k are bit for bit the same there (a frame
        changes a few hundred of the K components), computed for the others; returns self."""
        if previous is None or previous.scale.shape != self.scale.shape:
            return self
        changed = np.flatnonzero((self.scale.view(np.int64) != previous.scale.view(np.int64)).any(axis=(1, 2))
                                 | (self.nu.view(np.int64) != previous.nu.view(np.int64)))
        inverse, log_det_scale = previous.precision_scale.copy(), previous.log_det_scale.copy()
        log_det = previous.expected_log_det_precision.copy()
        if len(changed):
            inverse[changed] = np.linalg.inv(self.scale[changed])
            log_det_scale[changed] = np.linalg.slogdet(self.scale[changed])[1]
            log_det[changed] = _expected_log_det(self.nu[changed], log_det_scale[changed])
        self.__dict__.update(precision_scale=inverse, log_det_scale=log_det_scale, expected_log_det_precision=log_det)
        return self


def _expected_log_det(nu: np.ndarray, log_det_scale: np.ndarray) -> np.ndarray:
    """E[ln|Lambda_k|] = sum_i psi((nu_k + 1 - i) / 2) + D ln 2 - ln|Psi_k|, per component."""
    i = np.arange(1, DIM + 1)
    return digamma((nu[:, None] + 1 - i) / 2).sum(axis=1) + DIM * np.log(2.0) - log_det_scale


def posterior(prior: MixturePrior, prior_means: np.ndarray, prior_colours: np.ndarray,
              stats: SufficientStatistics) -> MixturePosterior:
    """Prior + statistics. prior_means m0 (K, 3), prior_colours a0 (K, 3)."""
    n = stats.counts
    beta = prior.mean_strength + n
    means = (prior.mean_strength * prior_means + stats.sum_x) / beta[:, None]
    scale = (prior.scale[None] + stats.sum_xx
             + prior.mean_strength * np.einsum("ki,kj->kij", prior_means, prior_means)
             - beta[:, None, None] * np.einsum("ki,kj->kij", means, means))
    scale = 0.5 * (scale + np.swapaxes(scale, 1, 2))
    tau, lam0 = prior.colour_precision, prior.colour_mean_precision
    lam = lam0 + tau * n
    colour_means = (lam0 * prior_colours + tau * stats.sum_c) / lam[:, None]
    return MixturePosterior(prior.concentration + n, beta, means, prior.covariance_strength + n, scale,
                            colour_means, lam)


def _log_wishart_normaliser(log_det_scale: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """ln B(W, nu) with ln|W| = -ln|Psi| (PRML B.79), (K,)."""
    i = np.arange(1, DIM + 1)
    return (0.5 * nu * log_det_scale - 0.5 * nu * DIM * np.log(2.0) - DIM * (DIM - 1) / 4 * np.log(np.pi)
            - gammaln((nu[:, None] + 1 - i) / 2).sum(axis=1))


def normal_wishart_kl(q: MixturePosterior, prior: MixturePrior, prior_means: np.ndarray) -> np.ndarray:
    """KL(q(mu_k, Lambda_k) || p(mu_k, Lambda_k)) per component, (K,) (PRML 10.74, 10.77)."""
    beta0, nu0 = prior.mean_strength, prior.covariance_strength
    e_log_det = q.expected_log_det_precision
    w = q.precision_scale
    diff = q.means - prior_means
    mahalanobis = np.einsum("ki,kij,kj->k", diff, w, diff)
    trace_prior = np.einsum("ij,kji->k", prior.scale, w)
    k = len(q.nu)
    log_b_prior = _log_wishart_normaliser(np.full(k, np.linalg.slogdet(prior.scale)[1]), np.full(k, nu0))
    log_b_q = _log_wishart_normaliser(q.log_det_scale, q.nu)
    e_log_p = (0.5 * (DIM * np.log(beta0 / (2 * np.pi)) + e_log_det - DIM * beta0 / q.beta - beta0 * q.nu * mahalanobis)
               + log_b_prior + 0.5 * (nu0 - DIM - 1) * e_log_det - 0.5 * q.nu * trace_prior)
    entropy_lambda = -log_b_q - 0.5 * (q.nu - DIM - 1) * e_log_det + 0.5 * q.nu * DIM
    e_log_q = 0.5 * e_log_det + 0.5 * DIM * np.log(q.beta / (2 * np.pi)) - 0.5 * DIM - entropy_lambda
    return e_log_q - e_log_p


def dirichlet_kl(alpha: np.ndarray, alpha0: np.ndarray) -> float:
    """KL(Dir(alpha) || Dir(alpha0))."""
    return float(gammaln(alpha.sum()) - gammaln(alpha).sum() - gammaln(alpha0.sum()) + gammaln(alpha0).sum()
                 + np.sum((alpha - alpha0) * (digamma(alpha) - digamma(alpha.sum()))))


def colour_kl(q: MixturePosterior, prior: MixturePrior, prior_colours: np.ndarray) -> np.ndarray:
    """KL(N(a_k, lam_k^-1 I) || N(a0_k, lam0^-1 I)) per component, (K,)."""
    ratio = prior.colour_mean_precision / q.colour_mean_precision
    return 0.5 * DIM * (ratio - 1 - np.log(ratio)) + 0.5 * prior.colour_mean_precision * np.sum(
        (q.colour_means - prior_colours) ** 2, axis=1)


def expected_log_joint_of_points(q: MixturePosterior, prior: MixturePrior, stats: SufficientStatistics) -> float:
    """sum_nk r_nk rho_nk from the statistics alone (rho: E[ln pi_k] + E[ln N(x_n)] + E[ln N(c_n)])."""
    m, s, t = q.means, stats.sum_x, stats.sum_xx
    outer = lambda a, b: np.einsum("ki,kj->kij", a, b)
    scatter = t - outer(m, s) - outer(s, m) + stats.counts[:, None, None] * outer(m, m)   # sum r (x - m)(x - m)^T
    quadratic = np.einsum("kij,kji->k", q.expected_precision, scatter)
    colour = (stats.sum_cc - 2 * np.sum(q.colour_means * stats.sum_c, axis=1)
              + stats.counts * np.sum(q.colour_means ** 2, axis=1))                    # sum r |c - a|^2
    per_component = stats.counts * q.assignment_constants(prior) - 0.5 * quadratic - 0.5 * prior.colour_precision * colour
    return float(per_component.sum())


def elbo(q: MixturePosterior, prior: MixturePrior, prior_means: np.ndarray, prior_colours: np.ndarray,
         stats: SufficientStatistics) -> float:
    """The evidence lower bound of the points summarised by `stats` under q (responsibilities
    as accumulated, globals as `q`): E[ln p(x, c, z | theta)] - E[ln q(z)] - KL(q(theta) || p(theta))."""
    alpha0 = np.full(len(q.alpha), prior.concentration)
    return (expected_log_joint_of_points(q, prior, stats) - float(stats.sum_r_log_r.sum())
            - dirichlet_kl(q.alpha, alpha0) - float(normal_wishart_kl(q, prior, prior_means).sum())
            - float(colour_kl(q, prior, prior_colours).sum()))
