"""The predictive-coding fixed point of a linear-Gaussian model is the exact posterior mean (numpy)."""
from __future__ import annotations

import numpy as np

from fg_engine import Gaussian, Graph, Scheduler
from fg_engine.continuous import Constant, GaussianFactor, GaussianObservation, GaussNewtonFlow, GradientFlow, Linear


def spd(rng, n):
    m = rng.normal(size=(n, n))
    return m @ m.T + n * np.eye(n)


def test_two_layer_fixed_point_equals_numpy_posterior():
    """x0 ~ N(m0, P0^-1), x1 ~ N(A x0 + b, P1^-1), y ~ N(B x1, P2^-1): gradient flow on (x0, x1)
    converges to the mean of the joint Gaussian posterior, solved in closed form."""
    rng = np.random.default_rng(3)
    n0, n1, ny = 3, 4, 5
    m0, A, b, B = rng.normal(size=n0), rng.normal(size=(n1, n0)), rng.normal(size=n1), rng.normal(size=(ny, n1))
    P0, P1, P2 = spd(rng, n0), spd(rng, n1), rng.uniform(0.5, 2.0, ny)
    y = rng.normal(size=ny)

    # Joint precision and information vector of z = [x0, x1].
    H = np.zeros((n0 + n1, n0 + n1))
    h = np.zeros(n0 + n1)
    H[:n0, :n0] += P0
    h[:n0] += P0 @ m0
    J = np.hstack([-A, np.eye(n1)])            # x1 - A x0 - b
    H += J.T @ P1 @ J
    h += J.T @ P1 @ b
    K = np.hstack([np.zeros((ny, n0)), B])
    H += K.T @ np.diag(P2) @ K
    h += K.T @ (P2 * y)
    g = Graph("lg")
    g.add_level("pc")
    x0 = g.add_variable(Gaussian("x0", dim=n0, level="pc"))
    x1 = g.add_variable(Gaussian("x1", dim=n1, level="pc"))
    g.add_factor(GaussianFactor("prior", x0, (), Constant(m0), P0, level="pc"))
    g.add_factor(GaussianFactor("hidden", x1, (x0,), Linear([A], b), P1, level="pc"))
    g.add_factor(GaussianObservation("sensor", "y", (x1,), Linear([B]), P2, level="pc"))
    g.observe("y", y)
    g.level("pc").rules[Gaussian] = GradientFlow(dt=1.0 / np.linalg.eigvalsh(H).max(), iterations=500)
    scheduler = Scheduler(g)
    for _ in range(60):
        scheduler.step()

    exact = np.linalg.solve(H, h)
    np.testing.assert_allclose(np.concatenate([x0.value, x1.value]), exact, atol=1e-6)
    # The free energy recorded per tick falls and ends at its minimum (the gradient is zero there).
    trace = scheduler.free_energy_trace("pc")[:, 1]
    assert trace[-1] < trace[0]
    assert np.all(np.diff(trace) <= 1e-12)


def test_order_two_belief_settles_with_zero_velocity():
    """In generalised coordinates the value still reaches the posterior mean and the velocity
    row goes to zero (no dynamics factor: only D mu moves the value)."""
    rng = np.random.default_rng(4)
    n = 3
    P, m, y, C = spd(rng, n), rng.normal(size=n), rng.normal(size=2), rng.normal(size=(2, n))
    g = Graph()
    g.add_level("pc")
    x = g.add_variable(Gaussian("x", dim=n, order=2, level="pc"))
    g.add_factor(GaussianFactor("prior", x, (), Constant(m), P, level="pc"))
    g.add_factor(GaussianObservation("sensor", "y", (x,), Linear([C]), 3.0, level="pc"))
    g.add_factor(GaussianFactor("still", x, (), Constant(np.zeros(n)), 1.0, level="pc", output_row=1))
    g.observe("y", y)
    g.level("pc").rules[Gaussian] = GradientFlow(dt=0.02, iterations=4000)
    Scheduler(g).step()
    exact = np.linalg.solve(P + 3.0 * C.T @ C, P @ m + 3.0 * C.T @ y)
    np.testing.assert_allclose(x.mean[0], exact, atol=1e-6)
    np.testing.assert_allclose(x.mean[1], 0.0, atol=1e-6)


def test_gauss_newton_flow_reaches_the_posterior_in_one_step():
    """On a linear-Gaussian model a long linearly implicit step is exact: one step lands on the posterior."""
    rng = np.random.default_rng(5)
    n, ny = 4, 6
    P, m, C, pi_y, y = spd(rng, n), rng.normal(size=n), rng.normal(size=(ny, n)), rng.uniform(0.5, 3, ny), rng.normal(size=ny)
    g = Graph()
    g.add_level("pc")
    x = g.add_variable(Gaussian("x", dim=n, level="pc"))
    g.add_factor(GaussianFactor("prior", x, (), Constant(m), P, level="pc"))
    g.add_factor(GaussianObservation("sensor", "y", (x,), Linear([C]), pi_y, level="pc"))
    g.observe("y", y)
    g.level("pc").rules[Gaussian] = GaussNewtonFlow(step=1e12, iterations=1, damping=0.0)
    Scheduler(g).step()
    exact = np.linalg.solve(P + C.T @ np.diag(pi_y) @ C, P @ m + C.T @ (pi_y * y))
    np.testing.assert_allclose(x.value, exact, atol=1e-9)
