"""Drawing resting poses for objects on receptacle surfaces without overlaps, within reach."""
from __future__ import annotations

import numpy as np

from tasks.context import LayoutContext
from tasks.ycb import ObjectKind

PLACE_REACH = 0.7          # surface points must lie this close to drivable floor (validity uses 0.8)
EDGE_MARGIN = 0.015
SPACING = 0.025
DROP = 0.002               # objects start this far above their surface


class SurfaceSampler:
    """Keeps, per receptacle, the discs (centre, radius) already taken by object starts and goals."""

    def __init__(self, context: LayoutContext, rng: np.random.Generator) -> None:
        self.context, self.rng = context, rng
        self.taken: dict[str, list[tuple[np.ndarray, float]]] = {name: [] for name in context.surfaces}

    def fits(self, receptacle: str, kind: ObjectKind) -> bool:
        surface = self.context.surfaces[receptacle]
        return kind.height <= surface.clearance - 0.01 and min(surface.half) > kind.radius + EDGE_MARGIN

    def sample(self, receptacle: str, kind: ObjectKind, tries: int = 40) -> np.ndarray | None:
        """A free resting centre (3,) for `kind` on `receptacle` (reserved on return), or None."""
        if not self.fits(receptacle, kind):
            return None
        surface = self.context.surfaces[receptacle]
        limit = surface.half - kind.radius - EDGE_MARGIN
        for _ in range(tries):
            uv = self.rng.uniform(-limit, limit)
            if any(np.linalg.norm(uv - centre) < kind.radius + radius + SPACING for centre, radius in self.taken[receptacle]):
                continue
            point = surface.to_world(np.array([[uv[0], uv[1], kind.height / 2 + DROP]]))[0]
            if self.context.reach.reach_distance(point[:2]) > PLACE_REACH:
                continue
            self.taken[receptacle].append((uv, kind.radius))
            return point
        return None
