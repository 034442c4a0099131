"""Streaming CAVI on the mixture map: ELBO ascent, recovery of known components, re-seeding, the
scheduler path, and quality against scikit-learn's batch BayesianGaussianMixture."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import linear_sum_assignment
from sklearn.mixture import BayesianGaussianMixture
from threadpoolctl import threadpool_limits

from fg_engine.exponential import (AllComponents, GaussianMixtureMap, MixturePrior, NearestComponents,
                                   PointCloudObservation, StreamingCAVI)
from fg_engine.graph import Graph
from fg_engine.scheduler import Scheduler
from mixture_scenes import known_mixture, multi_view_scene


def _map(components: int, sigma: float, seed: int = 1) -> GaussianMixtureMap:
    return GaussianMixtureMap("map", components=components, seed=seed,
                              prior=MixturePrior(covariance=np.eye(3) * sigma ** 2, colour_noise=0.1))


@settings(deadline=None, max_examples=8)
@given(seed=st.integers(0, 10_000), components=st.integers(2, 10))
def test_elbo_never_decreases_over_cavi_iterations_on_a_fixed_batch(seed, components):
    points, _, _ = known_mixture(np.random.default_rng(seed), points_per_component=150)
    mixture = _map(components, 0.3, seed)
    report = StreamingCAVI(AllComponents(), iterations=25, record_elbo=True).update(mixture, points)
    trace = np.array(report.elbo_trace)
    assert len(trace) == 2 * 25
    # every half-step (E, then M) is a coordinate-wise optimum: no decrease beyond rounding
    assert np.diff(trace).min() >= -1e-9 * np.abs(trace).max()
    assert trace[-1] > trace[0]


def test_known_components_are_recovered():
    """Tolerance: means within 0.02 m, covariances within 10 % (Frobenius, relative), weights
    within 0.02, for 2000 points per component (standard error of a mean is about 0.003 m)."""
    points, means, covariances = known_mixture(np.random.default_rng(3))
    mixture = _map(8, 0.3)
    StreamingCAVI(AllComponents(), iterations=60).update(mixture, points)
    fitted = mixture.plug_in()
    big = np.flatnonzero(fitted.counts > 0.05 * len(points))
    assert len(big) == 4
    cost = np.linalg.norm(fitted.means[big][:, None] - means[None], axis=2)
    rows, cols = linear_sum_assignment(cost)
    assert cost[rows, cols].max() < 0.02
    for r, c in zip(rows, cols):
        error = np.linalg.norm(fitted.covariances[big[r]] - covariances[c]) / np.linalg.norm(covariances[c])
        assert error < 0.10
    np.testing.assert_allclose(fitted.weights[big], 0.25, atol=0.02)


def test_online_map_matches_sklearn_batch_on_held_out_positions():
    """The online map (one CAVI pass per view, no points kept) scores held-out positions within
    0.1 nats/point of sklearn's batch fit on all training positions (full covariances, same K,
    max_iter 300, a Dirichlet-distribution weight prior as ours, its other priors at their defaults)."""
    train, frame = multi_view_scene(np.random.default_rng(0))
    test, _ = multi_view_scene(np.random.default_rng(1))
    k = 10
    mixture = _map(k, 0.3)
    rule = StreamingCAVI(AllComponents())
    for view in np.unique(frame):
        rule.update(mixture, train[frame == view])
    ours = mixture.plug_in().log_density_xyz(test[:, :3]).mean()
    with threadpool_limits(1):                      # BLAS threads oversubscribe a busy machine tenfold
        batch = BayesianGaussianMixture(n_components=k, covariance_type="full", max_iter=300, random_state=0,
                                        weight_concentration_prior_type="dirichlet_distribution").fit(train[:, :3])
    theirs = batch.score_samples(test[:, :3]).mean()
    print(f"held-out mean log density of positions: online {ours:.4f}, sklearn batch {theirs:.4f}")
    assert ours >= theirs - 0.1


def test_poorly_explained_points_get_unused_components():
    rng = np.random.default_rng(5)
    near = np.hstack([rng.normal(scale=0.05, size=(500, 3)), np.full((500, 3), 0.5)])
    far = near + np.array([5.0, 0, 0, 0, 0, 0])
    mixture = _map(20, 0.1)
    rule = StreamingCAVI(NearestComponents(8))
    first = rule.update(mixture, near)
    second = rule.update(mixture, far)
    assert first.seeded > 0 and second.seeded > 0
    fitted = mixture.plug_in()
    used = fitted.counts > 1
    assert (fitted.means[used, 0] > 4).any() and (fitted.means[used, 0] < 1).any()
    np.testing.assert_allclose(mixture.stats.counts.sum(), 1000, rtol=1e-9)


def test_unused_components_are_released_and_reused():
    rng = np.random.default_rng(6)
    mixture = _map(3, 0.1)
    rule = StreamingCAVI(AllComponents(), min_count=2.0)
    rule.update(mixture, np.hstack([rng.normal(scale=0.02, size=(200, 3)), np.full((200, 3), 0.5)]))
    lonely = np.array([[3.0, 3.0, 3.0, 0.5, 0.5, 0.5]])
    rule.update(mixture, lonely)                   # one point: its component absorbs < 2 points
    report = rule.update(mixture, lonely + np.array([-6.0, 0, 0, 0, 0, 0]))
    assert report.released >= 1 and report.seeded == 1
    assert mixture.stats.counts.sum() == pytest.approx(201.0)


def test_memory_is_fixed_by_the_number_of_components():
    rng = np.random.default_rng(8)
    mixture = _map(50, 0.1)
    sizes = [a.nbytes for a in mixture.stats.arrays()]
    rule = StreamingCAVI(NearestComponents(8))
    for _ in range(10):
        rule.update(mixture, np.hstack([rng.uniform(0, 3, size=(2000, 3)), rng.uniform(size=(2000, 3))]))
    assert [a.nbytes for a in mixture.stats.arrays()] == sizes
    assert mixture.stats.counts.sum() == pytest.approx(mixture.stats.counts[mixture.in_use].sum())


def test_the_scheduler_runs_the_rule_on_the_port_frames():
    points, _, _ = known_mixture(np.random.default_rng(2), points_per_component=200)
    graph = Graph("perception")
    graph.add_level("map")
    mixture = graph.add_variable(GaussianMixtureMap("map_mixture", level="map", components=8,
                                                        prior=MixturePrior(covariance=np.eye(3) * 0.09)))
    graph.add_factor(PointCloudObservation("head_points", mixture, port="head_camera"))
    scheduler = Scheduler(graph)                   # the default registry holds StreamingCAVI for the map
    graph.observe("head_camera", points)
    scheduler.run_level("map")
    assert mixture.frames == 1 and mixture.stats.counts.sum() == pytest.approx(len(points))
    assert graph.free_energy("map") == pytest.approx(-mixture.elbo())
    scheduler.run_level("map")                       # no new frame: nothing absorbed twice
    assert mixture.frames == 1


def test_redoing_only_the_points_near_new_components_matches_redoing_all():
    """NearestComponents with room for every component differs from AllComponents only in redoing
    just the points within 6 prior standard deviations of the components seeded in a frame."""
    rng = np.random.default_rng(9)
    frames = [np.hstack([rng.uniform(0, 2, size=(1500, 3)) * [1, 1, 0.1] + [shift, 0, 0], rng.uniform(size=(1500, 3))])
              for shift in (0.0, 1.5, 3.0)]
    maps = [_map(400, 0.05, seed=4), _map(400, 0.05, seed=4)]
    for mixture, candidates in zip(maps, (AllComponents(), NearestComponents(count=400, added_count=400))):
        rule = StreamingCAVI(candidates)
        for points in frames:
            rule.update(mixture, points)
    exact, near = maps
    assert exact.in_use.sum() == near.in_use.sum() > 50
    for a, b in zip(exact.stats.arrays(), near.stats.arrays()):      # far points' share of a seed: < e^-18 each
        assert np.abs(b - a).max() <= 1e-4 * (1 + np.abs(a).max())


def test_grid_k_nearest_matches_a_kd_tree():
    from scipy.spatial import cKDTree
    from fg_engine.exponential.nearest import k_nearest

    rng = np.random.default_rng(10)
    centres = rng.uniform(0, 4, size=(600, 3)) * [1, 1, 0.2]                # surface-like: thin in z
    queries = np.vstack([rng.uniform(-1, 5, size=(2000, 3)), centres[:300] + rng.normal(scale=0.02, size=(300, 3))])
    ours = k_nearest(centres, queries, 12)
    distance, _ = cKDTree(centres).query(queries, k=12)
    np.testing.assert_allclose(np.linalg.norm(centres[ours] - queries[:, None], axis=2), distance, atol=1e-12)
