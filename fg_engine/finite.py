"""The finiteness check of a tick's small readings.

`np.isfinite(x).all()` costs two numpy calls (about 2 us); a control tick checks several readings
of 1 to 14 numbers each, where Python's own check of the floats takes a fifth of that.
"""
from __future__ import annotations

import math

import numpy as np


def all_finite(values: np.ndarray) -> bool:
    """Whether every entry of a small float array is finite (np.isfinite(values).all())."""
    return all(map(math.isfinite, values.ravel().tolist()))
