"""The conjugate pieces against independent oracles: scikit-learn's variational M-step and E-step
(same priors, same responsibilities), Monte Carlo KL divergences with scipy's densities, and the
plug-in density against scipy's multivariate normal."""
from __future__ import annotations

import numpy as np
from scipy import stats as sps
from scipy.special import gammaln
from sklearn.mixture import BayesianGaussianMixture
from sklearn.mixture._gaussian_mixture import _compute_precision_cholesky

from fg_engine.exponential import AllComponents, GaussianMixtureMap, MixturePrior, SufficientStatistics
from fg_engine.exponential.kernels import assign_and_accumulate
from fg_engine.exponential.posterior import dirichlet_kl, normal_wishart_kl, posterior

K = 4
PRIOR = MixturePrior(concentration=0.7, mean_strength=0.5, covariance=np.diag([0.04, 0.09, 0.01]),
                     covariance_strength=4.5, colour_noise=0.1, colour_strength=2.0)
M0 = np.array([0.1, -0.2, 0.3])


def _data(rng, n=300):
    xyz = rng.normal(size=(n, 3)) * [0.5, 0.3, 0.2] + [0.0, 0.1, 0.5]
    return np.hstack([xyz, rng.uniform(size=(n, 3))])


def _stats(points, resp):
    x, c = points[:, :3], points[:, 3:]
    return SufficientStatistics(resp.sum(0), resp.T @ x, np.einsum("nk,ni,nj->kij", resp, x, x), resp.T @ c,
                                resp.T @ np.sum(c ** 2, axis=1), np.sum(resp * np.log(resp), axis=0))


def _sklearn_with_our_prior():
    g = BayesianGaussianMixture(n_components=K, covariance_type="full", reg_covar=0.0,
                                weight_concentration_prior_type="dirichlet_distribution")
    g.weight_concentration_prior_ = PRIOR.concentration
    g.mean_precision_prior_ = PRIOR.mean_strength
    g.mean_prior_ = M0
    g.degrees_of_freedom_prior_ = PRIOR.covariance_strength
    g.covariance_prior_ = PRIOR.scale
    return g


def test_m_step_matches_sklearn():
    rng = np.random.default_rng(0)
    points = _data(rng)
    resp = rng.dirichlet(np.ones(K), size=len(points))
    q = posterior(PRIOR, np.tile(M0, (K, 1)), np.full((K, 3), 0.5), _stats(points, resp))
    g = _sklearn_with_our_prior()
    g._m_step(points[:, :3], np.log(resp))
    np.testing.assert_allclose(q.alpha, g.weight_concentration_, rtol=1e-8)
    np.testing.assert_allclose(q.beta, g.mean_precision_, rtol=1e-8)
    np.testing.assert_allclose(q.means, g.means_, atol=1e-9)
    np.testing.assert_allclose(q.nu, g.degrees_of_freedom_, rtol=1e-8)
    np.testing.assert_allclose(q.scale / q.nu[:, None, None], g.covariances_, atol=1e-9)


def test_e_step_kernel_matches_sklearn_position_terms_plus_colour():
    rng = np.random.default_rng(1)
    points = _data(rng)
    q = posterior(PRIOR, np.tile(M0, (K, 1)), rng.uniform(size=(K, 3)),
                  _stats(points, rng.dirichlet(np.ones(K), size=len(points))))
    g = _sklearn_with_our_prior()
    g.weight_concentration_, g.mean_precision_, g.means_ = q.alpha, q.beta, q.means
    g.degrees_of_freedom_, g.covariances_ = q.nu, q.scale / q.nu[:, None, None]
    g.precisions_cholesky_ = _compute_precision_cholesky(g.covariances_, "full")
    position = g._estimate_weighted_log_prob(points[:, :3])                       # (n, K)
    tau, lam = PRIOR.colour_precision, q.colour_mean_precision
    colour = (1.5 * np.log(tau / (2 * np.pi)) - 1.5 * tau / lam
              - 0.5 * tau * np.sum((points[:, None, 3:] - q.colour_means[None]) ** 2, axis=2))
    rho = position + colour
    resp = np.exp(rho - rho.max(1, keepdims=True))
    resp /= resp.sum(1, keepdims=True)
    expected = _stats(points, resp)
    frame = SufficientStatistics.zeros(K)
    best = np.empty(len(points))
    candidates = AllComponents().candidates(q.means, np.arange(K), points[:, :3])
    assign_and_accumulate(points, candidates, q.means, q.expected_precision, q.assignment_constants(PRIOR),
                          q.colour_means, tau, *frame.arrays(), best)
    for ours, theirs in zip(frame.arrays(), expected.arrays()):
        np.testing.assert_allclose(ours, theirs, rtol=1e-7, atol=1e-9)


def test_normal_wishart_and_dirichlet_kl_match_monte_carlo():
    rng = np.random.default_rng(2)
    points = _data(rng, 40)
    prior_means = rng.normal(size=(K, 3)) * 0.1
    q = posterior(PRIOR, prior_means, np.full((K, 3), 0.5), _stats(points, rng.dirichlet(np.ones(K), size=40)))
    ours = normal_wishart_kl(q, PRIOR, prior_means)
    samples = 5_000
    for k in range(K):
        precisions = sps.wishart(df=q.nu[k], scale=np.linalg.inv(q.scale[k])).rvs(samples, random_state=rng)
        log_q = sps.wishart(df=q.nu[k], scale=np.linalg.inv(q.scale[k])).logpdf(np.moveaxis(precisions, 0, -1))
        log_p = sps.wishart(df=PRIOR.covariance_strength, scale=np.linalg.inv(PRIOR.scale)).logpdf(
            np.moveaxis(precisions, 0, -1))
        chol = np.linalg.cholesky(np.linalg.inv(precisions))
        z = rng.normal(size=(samples, 3))
        mu_q = q.means[k] + np.einsum("sij,sj->si", chol, z) / np.sqrt(q.beta[k])
        for precision_scale, mean, log_density in ((q.beta[k], q.means[k], "q"), (PRIOR.mean_strength, prior_means[k], "p")):
            diff = mu_q - mean
            value = (1.5 * np.log(precision_scale / (2 * np.pi)) + 0.5 * np.linalg.slogdet(precisions)[1]
                     - 0.5 * precision_scale * np.einsum("si,sij,sj->s", diff, precisions, diff))
            if log_density == "q":
                log_q = log_q + value
            else:
                log_p = log_p + value
        estimate = log_q - log_p
        assert abs(estimate.mean() - ours[k]) < 4 * estimate.std() / np.sqrt(samples) + 1e-3
    alpha, alpha0 = q.alpha, np.full(K, PRIOR.concentration)
    draws = np.clip(sps.dirichlet(alpha).rvs(samples, random_state=rng), 1e-300, None)
    log_ratio = (np.log(draws) @ (alpha - alpha0) + gammaln(alpha.sum()) - gammaln(alpha).sum()
                 - gammaln(alpha0.sum()) + gammaln(alpha0).sum())                 # ln Dir(alpha) - ln Dir(alpha0)
    assert abs(sps.dirichlet(alpha).logpdf(draws[0]) - sps.dirichlet(alpha0).logpdf(draws[0]) - log_ratio[0]) < 1e-8
    assert abs(log_ratio.mean() - dirichlet_kl(alpha, alpha0)) < 4 * log_ratio.std() / np.sqrt(samples)


def test_plug_in_density_matches_scipy_mixture():
    rng = np.random.default_rng(3)
    points = _data(rng)
    mixture = GaussianMixtureMap("m", components=K, prior=PRIOR)
    mixture.seed_components(np.arange(K), points[:K])
    mixture.absorb(_stats(points, rng.dirichlet(np.ones(K), size=len(points))))
    fitted = mixture.plug_in()
    test = _data(rng, 50)
    position = np.array([[sps.multivariate_normal(fitted.means[k], fitted.covariances[k]).pdf(x) for k in range(K)]
                         for x in test[:, :3]])
    np.testing.assert_allclose(fitted.log_density_xyz(test), np.log(position @ fitted.weights), rtol=1e-9)
    colour = np.array([[sps.multivariate_normal(fitted.colour_means[k], fitted.colour_variance * np.eye(3)).pdf(c)
                        for k in range(K)] for c in test[:, 3:]])
    np.testing.assert_allclose(fitted.log_density(test), np.log((position * colour) @ fitted.weights), rtol=1e-9)


def test_a_posterior_reusing_the_last_one_is_the_fresh_one_bit_for_bit():
    rng = np.random.default_rng(8)
    k = 60
    points = _data(rng, 400)
    prior_means, prior_colours = rng.normal(size=(k, 3)), rng.uniform(size=(k, 3))
    resp = rng.dirichlet(np.ones(k), size=len(points))
    before = _stats(points, resp)
    after = before.copy()
    changed = rng.choice(k, 9, replace=False)
    extra = _stats(points[:50], rng.dirichlet(np.ones(len(changed)), size=50))
    for a, b in zip(after.arrays(), extra.arrays()):
        a[changed] += b
    previous = posterior(PRIOR, prior_means, prior_colours, before)
    previous.precision_scale                                            # computed as an E-step would
    reused = posterior(PRIOR, prior_means, prior_colours, after).reusing(previous)
    fresh = posterior(PRIOR, prior_means, prior_colours, after)
    for name in ("precision_scale", "log_det_scale", "expected_log_det_precision", "expected_precision"):
        assert np.array_equal(getattr(reused, name), getattr(fresh, name)), name
        moved = np.flatnonzero((getattr(reused, name) != getattr(previous, name)).reshape(k, -1).any(axis=1))
        assert set(moved) == set(changed), name
    assert np.array_equal(reused.assignment_constants(PRIOR), fresh.assignment_constants(PRIOR))
    assert reused.assignment_constants(PRIOR) is reused.assignment_constants(PRIOR)      # kept
    other = MixturePrior(colour_noise=0.2)
    assert not np.array_equal(reused.assignment_constants(other), fresh.assignment_constants(PRIOR))


def test_the_maps_posterior_after_a_frame_is_the_fresh_one_bit_for_bit():
    from fg_engine.exponential import StreamingCAVI
    from fg_engine.exponential.posterior import posterior as fresh_posterior

    rng = np.random.default_rng(9)
    mixture = GaussianMixtureMap("m", components=200, prior=PRIOR, seed=1)
    rule = StreamingCAVI()
    for _ in range(4):
        rule.update(mixture, _data(rng, 300))
        q = mixture.posterior()
        fresh = fresh_posterior(PRIOR, mixture.prior_means, mixture.prior_colours, mixture.stats)
        for name in ("precision_scale", "log_det_scale", "expected_log_det_precision"):
            assert np.array_equal(getattr(q, name), getattr(fresh, name)), name
    assert mixture.in_use.sum() >= 5
