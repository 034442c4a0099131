"""Obstacle repulsion on a segment of the arm, as a force in a link's dynamics factor.

Segment between the positions of two pose beliefs, `own` and `other`. Once per tick (`refresh`)
the obstacle query answers for points along the segment; the nearest one fixes, for the tick,
the segment parameter s (measured from `own`), the obstacle point c and the unit normal
n = e0 / |e0| with e0 = c - p0 at the segment's point p0 then. Within the tick the obstacle is its
tangent plane at c: with p = (1 - s) t_own + s t_other, e = c - p and the distance to that plane
d = n . e (the paper's repulsor, DESIGN.md section 4, at the refresh point, where d = |e|):

    F = k (1/gamma - 1/d) n / d^2  when d < gamma, else 0,

and `own` feels (1 - s) F on its position components (the lever rule: the end nearer the
contact takes more of it). A segment point inside the obstacle (distance 0 from the query) is
pushed towards the nearest surface point instead (e mirrored for the tick).

Why the plane: the point repulsor k (1/gamma - 1/|e|) e / |e|^3 has a tangential stiffness
k (1/|e| - 1/gamma) / |e|^3 > 0 (sideways it pulls the segment round the point). In the flow's
linearly implicit step (I - h J) that term makes the system singular once h times it reaches 1,
and the beliefs jump: on the VBGS map's ellipsoids (h = 20) the arm's link beliefs jumped
1.7 m in one tick (TidyHouse val 0). The plane's Jacobian is -k g'(d) n n^T, negative along n
and zero across it, so the step stays well posed at any h, with the same force at the refresh
point. d is floored at FLOOR gamma. Inputs: own pose (7,), other pose (7,); output (7,).

`ObstaclePort` is the controller's obstacle input: an observation factor (no energy) on a port
that an obstacle source fills every tick with an `ObstacleQuery`; it answers `nearest` itself
(with the latest query; no obstacle before the first datum; spheres and boxes through their
compiled twins in models.haif.obstacle_queries), so the repulsors declared from the start follow
whatever the port was last fed (a moving sphere, the map) without a new controller.
"""
from __future__ import annotations

import numpy as np

from fg_engine.continuous import ContinuousFactor, Force
from fg_engine.errors import ObservationError
from fg_engine.observation import Observed
from models.haif.obstacle_queries import box_nearest, sphere_nearest
from models.obstacles import NO_OBSTACLES, BoxObstacles, ObstacleQuery, SphereObstacles


#: the repulsor's distance floor, as a fraction of gamma: a step can carry a segment point across
#: the tick's tangent plane (d <= 0), where 1/d^2 at a tiny d (1e-6 before) would swamp the
#: flow's linear system; below the floor the push is constant
FLOOR = 0.05


class ObstaclePort(Observed, ContinuousFactor):
    """Observation factor on `port` whose datum is an ObstacleQuery; attached to `variable` (a
    link belief) only so that it sits on the controller's level. No energy, no gradient."""

    kind = "observation"

    def __init__(self, name: str, port: str, variable, *, level: str = "") -> None:
        super().__init__(name, (variable,), level)
        self.port, self.query, self._set = port, NO_OBSTACLES, False

    def observe(self, value) -> None:
        if not callable(getattr(value, "nearest", None)):
            raise ObservationError(f"port {self.port!r}: expected an obstacle query (an object with nearest(points)), "
                                   f"got {type(value).__name__}")
        self.query, self._set = value, True

    @property
    def has_datum(self) -> bool:
        return self._set

    @property
    def empty(self) -> bool:
        """True when the latest datum is the empty query (no obstacle anywhere)."""
        return self.query is NO_OBSTACLES

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        query = self.query
        if type(query) is SphereObstacles:           # the compiled twins: the same numbers, ~10-50 x faster
            return sphere_nearest(np.ascontiguousarray(points, dtype=float).reshape(-1, 3), query.centres, query.radii)
        if type(query) is BoxObstacles:
            return box_nearest(np.ascontiguousarray(points, dtype=float).reshape(-1, 3), query.centres, query.halves,
                               query.rotations)
        return query.nearest(points)

    def energy(self) -> float:
        return 0.0

    def linearize(self):
        return None


class SegmentRepulsor(Force):
    input_dims, output_dim = (7, 7), 7
    parameters = frozenset({"gain", "gamma"})

    def __init__(self, obstacles: ObstacleQuery, gain: float, gamma: float, samples: int = 9) -> None:
        self.obstacles, self.gain, self.gamma = obstacles, float(gain), float(gamma)
        self.fractions = np.linspace(0.0, 1.0, samples)
        self.s, self.point, self.inside, self.normal = 0.0, None, False, np.zeros(3)

    def refresh(self, own: np.ndarray, other: np.ndarray) -> None:
        points = own[None, :3] + self.fractions[:, None] * (other[:3] - own[:3])[None, :]
        distance, closest = self.obstacles.nearest(points)
        best = int(np.argmin(distance))
        if not np.isfinite(distance[best]) or distance[best] >= self.gamma:
            self.point = None
            return
        self.s, self.point = float(self.fractions[best]), np.asarray(closest[best], float)
        # Inside an obstacle the query reports distance 0 and the nearest surface point; the
        # push must then go towards that point (outwards), so the tick's e is mirrored.
        self.inside = bool(distance[best] <= 0.0)
        e0 = (-1.0 if self.inside else 1.0) * (self.point - (own[:3] + self.s * (other[:3] - own[:3])))
        norm = float(np.sqrt(e0 @ e0))
        self.normal = e0 / norm if norm > 0.0 else np.zeros(3)

    @property
    def active(self) -> bool:
        return self.point is not None

    def release(self) -> None:
        """No obstacle near: the state a refresh leaves when nothing is within gamma."""
        self.point = None

    def evaluate(self, own: np.ndarray, other: np.ndarray):
        value = np.zeros(7)
        jacs = [np.zeros((7, 7)), np.zeros((7, 7))]
        if self.point is None:
            return value, jacs
        p = (1.0 - self.s) * own[:3] + self.s * other[:3]
        sign = -1.0 if self.inside else 1.0
        n = self.normal
        d = max(float(n @ (sign * (self.point - p))), FLOOR * self.gamma)   # distance to the tick's tangent plane
        if d >= self.gamma:
            return value, jacs
        g = (1.0 / self.gamma - 1.0 / d) / d ** 2
        dg = -2.0 / (self.gamma * d ** 3) + 3.0 / d ** 4
        lever = 1.0 - self.s
        value[:3] = lever * self.gain * g * n
        d_force_dd = lever * self.gain * dg * np.outer(n, n)       # dF/dd n^T; dd/dp = -sign n^T
        jacs[0][:3, :3] = -sign * d_force_dd * (1.0 - self.s)      # dp/dt_own = (1 - s) I
        jacs[1][:3, :3] = -sign * d_force_dd * self.s
        return value, jacs

    def __call__(self, own, other):
        return self.evaluate(own, other)[0]

    def jacobians(self, own, other):
        return self.evaluate(own, other)[1]
