"""The point-cloud port of a mixture map: a frame of points (n, 6) [x, y, z, r, g, b] waiting to be
absorbed by the map's update rule on its next run."""
from __future__ import annotations

from typing import Any

import numpy as np

from fg_engine.errors import ObservationError
from fg_engine.exponential.mixture import GaussianMixtureMap
from fg_engine.factor import Factor
from fg_engine.observation import Observed


def as_points(value: Any, port: str) -> np.ndarray:
    """A frame as a C-contiguous float (n, 6) array, checked (finite, six columns)."""
    points = np.ascontiguousarray(np.asarray(value, dtype=float))
    if points.ndim != 2 or points.shape[1] != 6:
        raise ObservationError(f"port {port!r} takes points (n, 6) [x, y, z, r, g, b], got shape {points.shape}")
    if not np.isfinite(points).all():
        raise ObservationError(f"port {port!r} got non-finite points")
    return points


class PointCloudObservation(Factor, Observed):
    """Binds a port to a `GaussianMixtureMap`. Holds the latest frame until the rule takes it.

    energy() is 0: once absorbed, a frame's terms live in the map's statistics and so in the map's
    own free energy (`GaussianMixtureMap.neg_entropy`); no past points are kept here.
    """

    kind = "observation"

    def __init__(self, name: str, mixture: GaussianMixtureMap, port: str, level: str = "") -> None:
        super().__init__(name, (mixture,), level or mixture.level)
        self.port = port
        self._frame: np.ndarray | None = None
        self._seen = False

    def observe(self, value: Any) -> None:
        self._frame = self.to_points(value)
        self._seen = True

    def to_points(self, value: Any) -> np.ndarray:
        """The datum as points (n, 6); subclasses convert other data (e.g. camera images)."""
        return as_points(value, self.port)

    @property
    def has_datum(self) -> bool:
        return self._seen

    def take(self) -> np.ndarray | None:
        """The pending frame (and forget it), or None."""
        frame, self._frame = self._frame, None
        return frame

    def energy(self) -> float:
        return 0.0
