"""Events: what a lower level reports upward, an observation for a modality of a level above."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Event:
    """An outcome for `modality`: an observation index, or a log-likelihood vector over its outcomes.

    Delivered by the scheduler to the observation port named `modality`; if that port's level is
    event-clocked, the event ticks it.
    """

    modality: str
    observation: int | np.ndarray
    source: str = ""
