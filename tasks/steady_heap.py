"""`frozen_heap()`: the control loop runs with every object made before it out of the cyclic
collector's reach.

An episode's set-up (MuJoCo model, numba dispatchers, the agent's graph, imported modules) leaves
over a hundred thousand long-lived objects (127,000 on TidyHouse). Without this, the collector's full pass walks all of
them whenever enough new objects have survived; measured on TidyHouse val 0, one such pass every
few thousand control steps took about 70 ms: two missed control periods at 30 Hz, and 0.02 ms a
step on average. `gc.freeze()` moves them to the permanent generation, so the loop's collections
only walk what the loop itself made. At the block's end they are handed back (`gc.unfreeze()`),
so an episode's garbage cycles are still collected before the next episode.
"""
from __future__ import annotations

import gc
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def frozen_heap() -> Iterator[None]:
    """Collect once, freeze what is alive for the block, unfreeze after it. Inside a block that
    already froze the heap (a caller's), it does nothing: only the outermost block unfreezes."""
    if gc.get_freeze_count():
        yield
        return
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()
