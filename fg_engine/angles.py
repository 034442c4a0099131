"""Angle wrapping, written once for the whole project: angles go to (-pi, pi] (DESIGN.md section 9).

wrap(a) = pi - ((pi - a) mod 2 pi), with mod as Python's (result in [0, 2 pi)), so pi stays pi and
-pi becomes pi. `wrap` serves numpy code (a scalar or an array of any shape); `wrap_compiled` is
the same function compiled by numba, for kernels that cannot call numpy-level Python;
`wrap_float` the same on one Python float (Python's float mod is numpy's: the same numbers, without
numpy's per-call cost in code that runs every tick).
"""
from __future__ import annotations

import math

import numpy as np

from fg_engine.compiled import kernel


def _wrapped(angle):
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


wrap_compiled = kernel(inline="always")(_wrapped)


def wrap(angle):
    """Angles (...) in radians wrapped to (-pi, pi]; a scalar gives a numpy float, an array an array."""
    return _wrapped(np.asarray(angle, float))


def wrap_float(angle: float) -> float:
    """One angle in radians wrapped to (-pi, pi], as a Python float."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)
