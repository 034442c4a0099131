"""all_finite against numpy's own check."""
import numpy as np

from fg_engine.finite import all_finite


def test_all_finite_agrees_with_numpy_on_readings_with_nan_and_infinities():
    rng = np.random.default_rng(0)
    specials = np.array([np.nan, np.inf, -np.inf, 1e308, -0.0, 5e-324])
    for _ in range(500):
        values = rng.normal(size=rng.integers(0, 15)) * 10.0 ** rng.integers(-300, 300)
        if len(values) and rng.random() < 0.5:
            values[rng.integers(len(values))] = rng.choice(specials)
        shaped = values.reshape(1, -1) if rng.random() < 0.3 else values
        assert all_finite(shaped) == bool(np.isfinite(shaped).all())
