"""The agent's `map` level: camera observations feed a VBGS map that answers the controller's
obstacle port and plans navigation's routes (`--map vbgs`; `--map vbgs-nav` routes only; the
default is the privileged floor grid).

    perception = MapPerception(MapSettings(every=15))
    agent = ActiveInferenceAgent(chain, geometry, perception=perception)
    env = TaskEnv(..., **perception.env_options())        # cameras on, rendered on the map's clock

At reset `MapPerception.declare(levels, obs)` adds the level (models.vbgs.declare_map, its own
clock: every `every` control steps, ports `head_camera` and `arm_camera`) to the agent's graph
and returns a `MapLevel`. Each agent step `MapLevel.feed(obs)` runs before the observation
binding:
1. when the map absorbed a frame since the last step, its answers are refreshed: the obstacle
   query the controller's obstacle port reads (`MapObstacles`) and the floor grid navigation plans
   on (models.agent.map_navigation; re-planned when the new grid blocks the route); the
   obstacles leave out the ellipsoids near the current object's start and goal (again whenever
   they move) and, for each joint motion, those beside the arm where it starts; none reach the
   port while the hand or the base is aimed (see `MapObstacles`);
2. fresh camera images (`camera_fresh` = 1) enter the camera ports as `CameraFrame`s, without the
   pixels the observation's self mask marks (the robot's links, the held object) and without
   pixels beyond `max_range`; the map level absorbs them when it is next due (stale images are
   never fed, so no frame is absorbed twice).
The floor grid is projected on the frame (origin, cells, resolution) of the privileged grid,
whose contents it never reads; the skill catalog's stand poses still come from the privileged grid.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from fg_engine.exponential import MixturePrior, StreamingCAVI
from models.agent.hierarchy import COMFORT, PLAN_MARGIN, ROUTE_PENALTY, AgentLevels
from models.agent.map_navigation import MapRouting
from models.haif.obstacle_queries import along_segments
from models.haif.schedule import FlowParams
from models.navigation import FreeSpace, GridPlanner, clearance_cost
from models.obstacles import NO_OBSTACLES, ObstacleQuery
from models.occupancy import OccupancyGrid
from models.task.structure import ARTICULATION_SKILLS, skill_kind
from models.vbgs import (CameraFrame, EllipsoidObstacles, MapHandles, PinholeIntrinsics, TreeNearestComponents,
                         declare_map)

CAMERAS = ("head", "arm")          # observation prefixes; ports are "<camera>_camera"
TOUCH_FRACTIONS = np.linspace(0.0, 1.0, 5)   # where along each arm segment the touch clearance is measured


class PerceptionError(ValueError):
    """Map settings out of range, or an observation without the camera entries the map needs."""


@dataclass(frozen=True)
class MapSettings:
    """every: the map level's period in control steps (and the cameras'); components, sigma: K and
    the prior component standard deviation (m); min_count: points a component needs to count as
    matter (obstacles, floor grid); factor: the ellipsoids' standard deviations; band: the heights
    (m) the floor grid projects; max_range: metres beyond which pixels are dropped (below the
    camera's empty reading); arm_reach: metres around the base within which components are the
    arm's obstacles; target_clearance: metres around the current target (obj_start, obj_goal)
    within which a component's ellipsoid is not an obstacle (the hand must reach them);
    touch_clearance: metres around the arm where a joint motion starts within which a component's
    ellipsoid is not an obstacle for that motion (the arm avoids what it swings towards, not what
    it starts beside: SetTable val 1-3 finished 4, 6, 4 of 8 stages at 0.02 m, 6, 7, 5 at 0.12 m,
    all 8 at 0.3 m);
    min_changed: floor cells that must change before navigation takes a new grid; arm_obstacles: whether the map fills the
    controller's obstacle port (off: the port stays empty, as with the privileged map, and the map
    serves navigation only); obstacle_range, obstacle_step: the controller's FlowParams while the
    port is filled (its defaults, 1 m and h = 1, keep the general rules on near any furniture and
    the base then crawls: TidyHouse val 0 moved 0.7 m in 400 steps, against 5 m with the fused
    plan)."""

    every: int = 15
    components: int = 4000
    sigma: float = 0.05
    min_count: float = 20.0
    factor: float = 2.0
    band: tuple[float, float] = (0.05, 1.5)
    max_range: float = 8.0
    arm_reach: float = 1.6
    target_clearance: float = 0.15
    touch_clearance: float = 0.3
    min_changed: int = 20
    arm_obstacles: bool = True
    obstacle_range: float = 0.3
    obstacle_step: float = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        if int(self.every) != self.every or self.every < 1:
            raise PerceptionError(f"MapSettings.every must be a positive integer, got {self.every!r}")
        for name in ("sigma", "factor", "max_range", "arm_reach"):
            if not getattr(self, name) > 0:
                raise PerceptionError(f"MapSettings.{name} must be > 0, got {getattr(self, name)!r}")
        if (not self.band[1] > self.band[0] or self.min_count < 0 or self.target_clearance < 0
                or self.touch_clearance < 0):
            raise PerceptionError(f"MapSettings: band low < high, min_count, target_clearance and touch_clearance "
                                  f">= 0, got {self.band}, {self.min_count}, {self.target_clearance}, "
                                  f"{self.touch_clearance}")

    def as_dict(self) -> dict:
        return {"map": "vbgs" if self.arm_obstacles else "vbgs-nav",
                **{k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}}


def camera_frames(obs: dict, max_range: float) -> dict[str, CameraFrame]:
    """{port: CameraFrame} of the observation's fresh images ({} when they are stale)."""
    if "camera_fresh" not in obs:
        raise PerceptionError("the map needs camera observations: make the environment with "
                              "MapPerception.env_options() (cameras on, camera_every = the map's period)")
    if float(np.asarray(obs["camera_fresh"]).reshape(-1)[0]) < 0.5:
        return {}
    frames = {}
    for camera in CAMERAS:
        depth = np.asarray(obs[f"{camera}_depth"])
        fx, fy, cx, cy = np.asarray(obs[f"{camera}_intrinsics"], float)
        pose = np.asarray(obs[f"{camera}_pose"], float)
        intrinsics = PinholeIntrinsics(depth.shape[1], depth.shape[0], fx, fy, cx, cy)
        frames[f"{camera}_camera"] = CameraFrame(obs[f"{camera}_rgb"], depth, intrinsics, pose[:3, 3], pose[:3, :3],
                                                 max_depth=max_range,
                                                 exclude=np.asarray(obs[f"{camera}_self"]).astype(bool))
    return frames


class MapObstacles:
    """The obstacle source of the controller's port: the map's ellipsoids near the base, without
    the floor's (below the band) and those near a target the hand must reach. `update` takes the
    map's components (on the map's clock), `exclude` the targets (whenever they change).

    While the controller is aimed (its goal has an ee position: a reach, a push, a place; or a base
    position: driving to a waypoint or a stand) the port holds no obstacle: the skill or the route
    chose that motion, and the arm's repulsion from the furniture beside it outweighed the pull.
    Pushing a drawer shut, the forearm over the cabinet held the hand 7 cm above the handle and
    every release timed out (SetTable val 0); turning on a stand beside a counter, the carried
    arm's repulsion stopped the turn and the drive never arrived (PrepareGroceries val 6). The
    map guards the arm when it moves on its own: folding and unfolding (joint goals only), and
    then only from what the arm swings towards: ellipsoids within touch_clearance of the arm where
    the motion starts are left out (see `exclude`).

    While a skill works an articulated part (opening or closing a drawer or a door: `handling`)
    the port holds no obstacle either: the part moves, so the map's record of it is stale (the
    closed door stays in the map once it is open), and the repulsion from the part the hand holds
    or has just let go drags it. Folding back from the fridge door it had opened, the arm's
    repulsion from the door's ellipsoids drove the base back and pulled the door from 1.52 to
    0.53 rad, and the apple's pick behind it failed three times (SetTable val 9)."""

    def __init__(self, settings: MapSettings) -> None:
        self.settings = settings
        self.query: ObstacleQuery = NO_OBSTACLES
        self.candidates: EllipsoidObstacles | None = None       # the last update's, before `exclude`
        self.aimed = False
        self.handling = False
        self._targets: tuple[np.ndarray, np.ndarray] | None = None     # the last exclude()'s (targets, touching)

    def current(self) -> ObstacleQuery:
        return NO_OBSTACLES if self.aimed or self.handling else self.query

    def update(self, handles: MapHandles, base_xy: np.ndarray) -> None:
        """The map's components that count as matter, off the floor, within arm_reach of the base."""
        s = self.settings
        mixture = handles.mixture.plug_in()
        means = mixture.means
        keep = mixture.counts >= s.min_count
        keep &= means[:, 2] > s.band[0]
        keep &= np.linalg.norm(means[:, :2] - np.asarray(base_xy, float)[None], axis=1) <= s.arm_reach
        self.candidates = EllipsoidObstacles(means[keep], mixture.covariances[keep], s.factor)
        self._targets = None

    def exclude(self, targets: np.ndarray, touching: np.ndarray) -> None:
        """targets (t, 3): points whose ellipsoids within target_clearance are not obstacles (the
        table top under an object has its mean far from it, its surface 3 cm below the grasp point);
        touching (m, 3): points along the arm where the current motion started, whose ellipsoids
        within touch_clearance are not obstacles either. A motion that starts beside an ellipsoid
        is pushed at once, and the push leaves the arm's link beliefs off their kinematics for
        hundreds of ticks: after releasing the fridge door the hand sat inside the door's
        ellipsoids; folding 3 cm from a cabinet left the hand's belief 0.11 m from the hand and
        the drive that followed stopped 0.65 m short of its stand (SetTable val 1)."""
        targets = np.asarray(targets, float).reshape(-1, 3)
        touching = np.asarray(touching, float).reshape(-1, 3)
        if self.candidates is None or (self._targets is not None and np.array_equal(targets, self._targets[0])
                                       and np.array_equal(touching, self._targets[1])):
            return
        self._targets = (targets.copy(), touching.copy())
        s = self.settings
        clear = self.candidates.without_near(targets, s.target_clearance).without_near(touching, s.touch_clearance)
        self.query = clear if len(clear.means) else NO_OBSTACLES


def _route_search(space: FreeSpace) -> GridPlanner:
    """A* on the map's free space with the agent's clearance cost (as models.agent.hierarchy plans)."""
    return GridPlanner(space, clearance_cost(space, COMFORT, ROUTE_PENALTY))


class MapLevel:
    """The declared map level of one episode: feed(obs) each step (see the module docstring)."""

    def __init__(self, settings: MapSettings, handles: MapHandles, levels: AgentLevels) -> None:
        self.settings, self.handles, self.graph = settings, handles, levels.graph
        self.controller_goal = levels.controller.goal
        self.skills = levels.skills
        self._arm = levels.controller.arm.segment_points
        self._revision, self._touching = -1, np.zeros((0, 3))
        self.obstacles = MapObstacles(settings)
        floor = levels.facts.floor
        self._frame = (floor.origin, floor.shape, floor.resolution)
        self.routing = MapRouting(levels.navigation.route, self.floor(), PLAN_MARGIN / floor.resolution,
                                  settings.min_changed, search=_route_search)
        self._absorbed = handles.mixture.frames
        self.fed = 0                       # camera frames fed to the ports

    def floor(self) -> OccupancyGrid:
        """The map projected on the privileged grid's frame."""
        origin, shape, resolution = self._frame
        s = self.settings
        return self.handles.floor(origin, shape, resolution, band=s.band, factor=s.factor, min_count=s.min_count)

    def feed(self, obs: dict) -> None:
        if self.handles.mixture.frames != self._absorbed:
            self._absorbed = self.handles.mixture.frames
            pose = np.asarray(obs["base_pose"], float)
            if self.settings.arm_obstacles:
                self.obstacles.update(self.handles, pose[:2])
            self.routing.update(self.floor(), pose)
        if self.settings.arm_obstacles:
            if self.controller_goal.revision != self._revision:    # a new motion: where the arm starts it
                self._revision = self.controller_goal.revision
                self._touching = along_segments(self._arm, TOUCH_FRACTIONS)
            self.obstacles.exclude(np.stack([obs["obj_start"], obs["obj_goal"]]), self._touching)
            goal = self.controller_goal.goal
            self.obstacles.aimed = goal.ee_position is not None or goal.base_position is not None
            self.obstacles.handling = skill_kind(self.skills.active()) in ARTICULATION_SKILLS
        for port, frame in camera_frames(obs, self.settings.max_range).items():
            self.graph.observe(port, frame)
            self.fed += 1

    def telemetry(self) -> dict:
        """The components that count as matter (a recording draws them as ellipsoids)."""
        mixture = self.handles.mixture.plug_in()
        keep = mixture.counts >= self.settings.min_count
        return {"frames": self.handles.mixture.frames, "means": mixture.means[keep],
                "covariances": mixture.covariances[keep], "colours": mixture.colour_means[keep]}


class MapPerception:
    """What the agent is given: the settings; declares the map level into each episode's graph."""

    def __init__(self, settings: MapSettings = MapSettings()) -> None:
        self.settings = settings

    def env_options(self) -> dict:
        """The environment options the map needs: cameras on, rendered on the map's clock."""
        return {"cameras": True, "camera_every": self.settings.every}

    def controller_params(self) -> dict:
        """declare_whole_body keywords for an agent with this map (its obstacle schedule)."""
        if not self.settings.arm_obstacles:
            return {}
        return {"flow": FlowParams(obstacle_range=self.settings.obstacle_range, obstacle_step=self.settings.obstacle_step)}

    def declare(self, levels: AgentLevels) -> MapLevel:
        """Add the map level to the episode's graph (before its scheduler first runs)."""
        s = self.settings
        handles = declare_map(levels.graph, "map", every=s.every, cameras=tuple(f"{c}_camera" for c in CAMERAS),
                              components=s.components, seed=s.seed,
                              prior=MixturePrior(covariance=np.eye(3) * s.sigma ** 2),
                              # exact k nearest by KD-tree: a view into an unmapped room stays cheap
                              rule=StreamingCAVI(TreeNearestComponents()))
        return MapLevel(s, handles, levels)


#: the agent's map choices (`aif episode --map`, `aif bench --map`): name -> the perception to give
#: the agent (None: navigation on the privileged floor grid, no obstacles; vbgs-nav: the map routes
#: navigation and leaves the obstacle port empty, like for like with the privileged map)
MAP_CHOICES = {"privileged": lambda: None, "vbgs": MapPerception,
               "vbgs-nav": lambda: MapPerception(MapSettings(arm_obstacles=False))}


def perception_for(choice: str) -> MapPerception | None:
    """The perception of a map choice; PerceptionError for an unknown name."""
    if choice not in MAP_CHOICES:
        raise PerceptionError(f"unknown map {choice!r} (choose from {', '.join(MAP_CHOICES)})")
    return MAP_CHOICES[choice]()
