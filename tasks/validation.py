"""Is an episode physically sound and solvable? The checks behind examples/validate_episodes.py.

An episode (with the robot's start from a seed) is valid when:

1. settling: after 1 s of physics (the Fetch in the scene at its start, arm at rest, zero action)
   no object's centre has moved more than 1 cm and no contact of an object penetrates more than
   5 mm; the robot touches nothing but the floor at its start;
2. goals: every target's start and goal centre rests on its receptacle's surface, the object's
   whole disc inside the surface, and no other object stands on the goal;
3. paths: on the privileged floor grid, the robot's start cell has a breadth-first path to the
   pick region and to the place region of every target (traversable cells within 0.8 m of the
   object's start, of its goal); along every such path a 0.3 m-radius, 1.5 m-tall cylinder (the
   footprint, collision group PROBE) touches no wall, furniture or articulated part in MuJoCo.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import mujoco
import numpy as np

from robots.fetch import FOOTPRINT_RADIUS
from tasks.apartment.catalog import layout
from tasks.apartment.build import build_apartment
from tasks.context import layout_context, set_articulation
from tasks.episode_spec import Episode
from tasks.episode_generation import robot_start
from tasks.floor_grid import Z_BAND
from tasks.reachability import REACH, bfs, path_to
from tasks.scene import episode_with_robot, forward_awake
from tasks.collision_groups import GROUP_MARKER, PROBE
from tasks.ycb import kind

SETTLE_SECONDS = 1.0
MAX_DISPLACEMENT = 0.01
MAX_PENETRATION = 0.005
SURFACE_TOLERANCE = 0.01
PROBE_BODY = "validation_probe"


@dataclass(frozen=True)
class EpisodeCheck:
    """The measured figures of one (episode, seed) and the list of failed checks (empty: valid)."""

    task: str
    split: str
    index: int
    seed: int
    max_displacement: float            # m, over all objects after settling
    max_penetration: float             # m, over all contacts that involve an object
    path_cells: int                    # floor cells swept by the footprint probe
    problems: tuple[str, ...] = field(default=())

    @property
    def valid(self) -> bool:
        return not self.problems


def _geom_label(model: mujoco.MjModel, geom: int) -> str:
    name = model.geom(geom).name
    return name or f"geom {geom} of body {model.body(model.geom_bodyid[geom]).name!r}"


def settle(episode: Episode, pose: tuple[float, float, float]) -> tuple[float, float, list[str]]:
    """Simulate the episode's scene 1 s with the Fetch at `pose`; returns (largest object
    displacement, deepest object contact penetration, problems)."""
    model, data, robot = episode_with_robot(episode)
    robot.set_base_pose(*pose)
    problems = []
    robot_bodies = _robot_bodies(model)
    floor = model.geom("apartment_floor").id
    mujoco.mj_forward(model, data)
    for contact in data.contact[:data.ncon]:
        a, b = int(contact.geom1), int(contact.geom2)
        touches_robot = int(model.geom_bodyid[a]) in robot_bodies or int(model.geom_bodyid[b]) in robot_bodies
        if touches_robot and floor not in (a, b):
            other = b if int(model.geom_bodyid[a]) in robot_bodies else a
            problems.append(f"robot start touches {_geom_label(model, other)}")
    problems = sorted(set(problems))
    bodies = np.array([model.body(spec.name).id for spec in episode.objects])
    before = data.xipos[bodies].copy()
    for _ in range(int(round(SETTLE_SECONDS / (model.opt.timestep * 8)))):
        robot.step(np.zeros(10))
    moved = np.linalg.norm(data.xipos[bodies] - before, axis=1)
    forward_awake(model, data)                   # objects at rest sleep: their contacts count too
    object_geoms = np.isin(model.geom_bodyid, bodies)
    depth = [-float(c.dist) for c in data.contact[:data.ncon] if object_geoms[c.geom1] or object_geoms[c.geom2]]
    penetration = max(depth + [0.0])
    worst = int(np.argmax(moved))
    if moved[worst] > MAX_DISPLACEMENT:
        spec = episode.objects[worst]
        problems.append(f"{spec.name} ({spec.kind} on {spec.receptacle}) moved {moved[worst] * 100:.1f} cm")
    if penetration > MAX_PENETRATION:
        problems.append(f"an object contact penetrates {penetration * 1000:.1f} mm")
    return float(moved.max()), penetration, problems


def _robot_bodies(model: mujoco.MjModel) -> set[int]:
    base = model.body("base_link").id
    return {b for b in range(model.nbody) if b == base or _descends(model, b, base)}


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body != 0:
        body = int(model.body_parentid[body])
        if body == ancestor:
            return True
    return False


def goal_problems(episode: Episode) -> list[str]:
    """Targets whose start or goal centre does not rest on its receptacle's surface, or whose goal
    another object's start already covers (their upright cylinders around the centres intersect)."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    problems = []
    for k, target in enumerate(episode.targets, start=1):
        object_kind = kind(episode.object(target.object).kind)
        for what, point, receptacle in (("start", target.start, target.start_receptacle),
                                        ("goal", target.goal, target.goal_receptacle)):
            surface = context.surfaces.get(receptacle)
            if surface is None or not surface.holds(np.array(point), object_kind.height, margin=object_kind.radius,
                                                    tolerance=SURFACE_TOLERANCE):
                problems.append(f"target {k} {what} {np.round(point, 3).tolist()} is not on {receptacle}")
        for other in episode.objects:
            other_kind = kind(other.kind)
            gap = np.linalg.norm(np.subtract(other.pos[:2], target.goal[:2])) - other_kind.radius - object_kind.radius
            overlap = abs(other.pos[2] - target.goal[2]) < (other_kind.height + object_kind.height) / 2
            if other.name != target.object and gap < 0 and overlap:
                problems.append(f"target {k} goal is covered by {other.name}")
    return problems


@lru_cache(maxsize=8)
def _probe_scene(macro: int, micro: int, articulation: tuple[tuple[str, float], ...]):
    """The empty apartment with a footprint cylinder on planar slides, compiled once per state."""
    apartment = build_apartment(layout(macro, micro))
    body = apartment.spec.worldbody.add_body(name=PROBE_BODY)
    body.add_joint(name=f"{PROBE_BODY}_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name=f"{PROBE_BODY}_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    low, high = Z_BAND
    geom = body.add_geom(name=PROBE_BODY, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[FOOTPRINT_RADIUS, (high - low) / 2, 0],
                         pos=[0, 0, (high + low) / 2], group=GROUP_MARKER)
    PROBE.apply(geom)
    model = apartment.spec.compile()
    data = mujoco.MjData(model)
    set_articulation(model, data, articulation)
    return model, data


def sweep_contacts(episode: Episode, points: np.ndarray) -> list[str]:
    """Names of the geoms the footprint probe touches at any of the floor points (n, 2)."""
    model, data = _probe_scene(episode.macro, episode.micro, episode.articulation)
    probe = model.geom(PROBE_BODY).id
    qx, qy = model.joint(f"{PROBE_BODY}_x").qposadr[0], model.joint(f"{PROBE_BODY}_y").qposadr[0]
    touched = set()
    for x, y in points:
        data.qpos[qx], data.qpos[qy] = x, y
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        for contact in data.contact[:data.ncon]:
            if probe in (contact.geom1, contact.geom2):
                touched.add(_geom_label(model, contact.geom2 if contact.geom1 == probe else contact.geom1))
    return sorted(touched)


def path_problems(episode: Episode, pose: tuple[float, float, float]) -> tuple[int, list[str]]:
    """Breadth-first paths from the start to each target's pick and place regions, swept by the
    footprint probe in MuJoCo. Returns (cells swept, problems)."""
    context = layout_context(episode.macro, episode.micro, episode.articulation)
    grid, reach = context.grid, context.reach
    start = tuple(int(c) for c in grid.to_cell(np.array(pose[:2])))
    parents = bfs(reach.traversable, start)
    reached = parents >= 0
    if not reached.any():
        return 0, [f"robot start {np.round(pose[:2], 2).tolist()} is not on traversable floor"]
    problems, cells = [], {start}
    for k, target in enumerate(episode.targets, start=1):
        for what, point in (("pick", target.start), ("place", target.goal)):
            region = reach.region(np.array(point[:2]), REACH) & reached
            if not region.any():
                problems.append(f"target {k}: no path to its {what} region (floor within {REACH} m)")
                continue
            centres = grid.to_world(np.argwhere(region))
            goal = np.argwhere(region)[int(np.argmin(np.linalg.norm(centres - np.array(point[:2]), axis=1)))]
            cells.update(path_to(parents, (int(goal[0]), int(goal[1]))))
    touched = sweep_contacts(episode, grid.to_world(np.array(sorted(cells))))
    if touched:
        problems.append(f"the footprint swept along the paths touches {', '.join(touched)}")
    return len(cells), problems


def check_episode(episode: Episode, seed: int) -> EpisodeCheck:
    """Run every check on `episode` with the robot start of `seed`."""
    pose = robot_start(episode, seed)
    displacement, penetration, problems = settle(episode, pose)
    problems += goal_problems(episode)
    swept, path_issues = path_problems(episode, pose)
    return EpisodeCheck(episode.task, episode.split, episode.index, seed, displacement, penetration, swept,
                        tuple(problems + path_issues))
