"""Policy enumeration: every sequence of joint actions over a planning horizon."""
from __future__ import annotations

import itertools
from typing import Sequence

import numpy as np


def enumerate_policies(control_sizes: Sequence[int], policy_len: int) -> np.ndarray:
    """All policies, shape (num_policies, policy_len, num_controls), int.

    The order is pymdp.control.construct_policies': itertools.product over the controls of step 0,
    then those of step 1, ..., the first control of the first step varying slowest.
    """
    sizes = list(control_sizes) * policy_len
    flat = np.array(list(itertools.product(*[range(n) for n in sizes])), dtype=np.int64)
    return flat.reshape(len(flat), policy_len, len(control_sizes))


def count_policies(control_sizes: Sequence[int], policy_len: int) -> int:
    return int(np.prod(control_sizes, dtype=np.int64)) ** policy_len if control_sizes else 1
