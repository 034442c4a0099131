"""fg_engine.angles.wrap against an independent oracle (math.remainder) and its (-pi, pi] edges;
its compiled and Python-float forms equal it bit for bit."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from fg_engine.angles import wrap, wrap_compiled, wrap_float


def _oracle(angle: float) -> float:
    """IEEE remainder of angle by 2 pi lies in [-pi, pi]; -pi is moved to pi."""
    r = math.remainder(angle, 2.0 * math.pi)
    return math.pi if r <= -math.pi else r


@settings(deadline=None, max_examples=300)
@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_matches_the_remainder_oracle_on_the_circle(angle):
    wrapped = float(wrap(angle))
    assert -math.pi < wrapped <= math.pi
    # the same point of the circle (an angle offset of a whole number of turns) ...
    assert abs(math.sin(wrapped) - math.sin(angle)) < 1e-9 and abs(math.cos(wrapped) - math.cos(angle)) < 1e-9
    # ... and the oracle's representative, up to the rounding of a large angle's offset
    assert abs(wrapped - _oracle(angle)) < 1e-12 * max(1.0, abs(angle)) or abs(abs(wrapped) - math.pi) < 1e-9


def test_wrap_keeps_pi_and_moves_minus_pi_to_pi():
    assert float(wrap(math.pi)) == math.pi
    assert float(wrap(-math.pi)) == math.pi
    assert float(wrap(0.0)) == 0.0
    assert wrap_float(math.pi) == wrap_float(-math.pi) == math.pi and type(wrap_float(-math.pi)) is float
    np.testing.assert_allclose(wrap(np.array([3 * math.pi, -3 * math.pi, 2 * math.pi + 0.5, -0.5])),
                               [math.pi, math.pi, 0.5, -0.5], atol=1e-12)


@settings(deadline=None, max_examples=100)
@given(st.floats(-1e3, 1e3, allow_nan=False))
def test_the_compiled_form_equals_the_numpy_form_bit_for_bit(angle):
    assert wrap_compiled(angle) == float(wrap(angle)) == wrap_float(angle)
    arr = np.array([angle, -angle, angle + math.pi])
    np.testing.assert_array_equal(wrap_compiled(arr), wrap(arr))
