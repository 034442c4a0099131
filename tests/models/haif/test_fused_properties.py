"""Property: whatever a user changes between ticks, the fused plan computes what the general rules
compute. Two controllers (FlowParams(fused=False), the general rules; fused=True, the lowered
plan) are fed the same observations for 300 ticks while random changes hit both alike: g_e,
dynamics and proprioceptive precisions (in place and replaced), goal gains, the hand's and the
joint attractors' max speeds, the attractor coupling N, joint-limit repulsors, the base coupling
kappa, new goals, and spheres appearing next to the arm, kept 8 or 11 cm from its segments
(inside the repulsors' 12 cm range) as it moves, and leaving (in a fixed schedule, cubes in the
spheres' places for the box query, and ellipsoids for a query without a compiled twin). Commands
and beliefs agree to 1e-9 every tick.

Closer, the repulsors' 1/d^5 curvature makes the comparison meaningless: at 3 cm the implicit
step's system has condition numbers 1e14 to 1e20 (measured on the general path), and at 5 cm the
flow amplifies rounding: the two paths, whose factor terms agree to 1e-16 relative, drift apart
from 1e-15 to 1e-12 in 40 ticks and to 1e-3 in 160 (measured, whole body); not compared there.
A base coupling kappa above 1 amplifies rounding too, in the transient after a new goal: on the
general path alone, a 1e-13 nudge of the ee belief grew to 1.5e-9 (kappa 2) and 1.7e-8 (kappa 4)
within 50 ticks, and stayed 1e-13 at kappa 0.5 and 1 (a falsifying example with kappa 4 had the
two paths 8.5e-9 apart); the sampled kappas stay at or below 1. A hand-goal coupling N of
entries N(0, 0.05^2) makes the whole body chaotic in some schedules: on the general path alone, a
1e-13 nudge of the ee belief when N is set grew to 8e-8 (hand gain 3, N from seed 0), 2e-4 (seed
1) and 3e-2 (gain 2, seed 446, with a g_e precision change) (the two paths were 1e-8, 3e-4 and
5e-4 apart). With entries N(0, 0.02^2) those schedules keep the paths within 1e-13, and such an
N still moves the commands by 0.13 to 0.78 rad/s (so a coupling that failed to reach a path
would show): the sampled couplings are of that size."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from arms import compiled
from fg_engine.continuous import Precision
from models.goals import GoalGains, GoalSet
from models.haif.arm import ArmParams
from models.haif.schedule import FlowParams
from models.haif.standalone import standalone_arm, standalone_whole_body
from models.haif.whole_body import BaseGeometry
from models.haif.obstacle_force import SegmentRepulsor
from models.obstacles import BoxObstacles, MovingSpheres
from models.vbgs import EllipsoidObstacles
from robots.chain import extract_chain

TICKS = 300
FAR = np.array([[20.0, 20.0, 20.0]] * 3)
RADIUS = 0.05
DECLARED: dict[int, dict] = {}              # controller -> factor name -> its declared precision

scale = st.sampled_from([0.3, 0.5, 2.0, 10.0])     # times the declared value


change = st.one_of(
    st.tuples(st.just("precision"), st.sampled_from(["g_e0", "g_e3", "g_ee", "ee_dynamics", "joint_dynamics2",
                                                      "link_dynamics4"]), scale, st.booleans()),
    st.tuples(st.just("proprio"), scale, st.booleans()),
    st.tuples(st.just("joint_gain"), st.integers(0, 6), st.sampled_from([0.0, 0.3, 2.0])),
    st.tuples(st.just("ee_gain"), st.sampled_from([0.5, 1.0, 3.0])),
    st.tuples(st.just("max_speed"), st.sampled_from([0.02, 0.1, np.inf])),
    st.tuples(st.just("joint_speed"), st.integers(0, 6), st.sampled_from([0.05, 0.5, np.inf])),
    st.tuples(st.just("coupling"), st.integers(0, 2 ** 16)),
    st.tuples(st.just("limits"), st.integers(0, 6), st.sampled_from([0.0, 0.002, 0.05]), st.sampled_from([0.05, 0.3])),
    st.tuples(st.just("spheres"), st.integers(0, 2 ** 16), st.sampled_from([0.08, 0.11, None])),
    st.tuples(st.just("goal"), st.integers(0, 2 ** 16)),
    st.tuples(st.just("kappa"), st.sampled_from([0.2, 0.5, 1.0])),
)
schedule = st.lists(st.tuples(st.integers(0, TICKS - 1), change), min_size=4, max_size=14)


def apply(controller, spheres, item, root: str) -> None:
    """One change, by names, to a controller (the same change is applied to both)."""
    graph, arm = controller.graph, controller.handles.arm
    kind, *args = item
    declared = DECLARED.setdefault(id(controller), {})
    if kind == "precision":
        factor = graph.factors[f"{root}.{args[0]}"]
        value = declared.setdefault(factor.name, factor.precision.value.copy()) * args[1]
        if args[2]:
            factor.precision.value[:] = value
        else:
            factor.precision = Precision(value, value.size, factor.name)
    elif kind == "proprio":
        factor = arm.proprioception
        positions = declared.setdefault(factor.name, factor.pi[:factor.n].copy()) * args[0]
        if args[1]:
            factor.pi[:factor.n] = positions                                   # in place
        else:
            factor.pi = np.concatenate([positions, factor.pi[factor.n:]])      # replaced
    elif kind == "joint_gain":
        arm.joint_goals[args[0]].gain = args[1]
        arm.joint_goals[args[0]].setpoint[0] = 0.3
    elif kind == "ee_gain":
        arm.ee_goal.gain = args[0]
    elif kind == "max_speed":
        arm.ee_goal.max_speed = args[0]
    elif kind == "joint_speed":
        arm.joint_goals[args[0]].max_speed = args[1]
    elif kind == "coupling":
        rng = np.random.default_rng(args[0])
        coupling = np.zeros((7, 7))
        coupling[:3, :3] = rng.normal(scale=0.02, size=(3, 3))    # see the module docstring
        if args[0] % 2:
            arm.ee_goal.coupling = coupling                     # replaced
        else:
            arm.ee_goal.coupling[:] = coupling                  # in place
    elif kind == "limits":
        limits = graph.factors[f"{root}.joint_dynamics{args[0]}"].forces[1][0]
        limits.gain, limits.gamma = args[1], args[2]
    elif kind == "goal":
        rng = np.random.default_rng(args[0])
        target = controller.handles.ee_position(rng.uniform(-0.8, 0.8, 7), *(() if root == "arm" else (np.zeros(3),)))
        controller.write_goal(GoalSet(ee_position=target, gains=GoalGains(ee=float(rng.uniform(0.5, 2.0)))))
    elif kind == "kappa" and root != "arm":
        graph.factors["wb.g_root"].weights[0] = args[0]


class SphereSchedule:
    """Spheres kept each tick at `clearance` (m) from chosen points of the arm's segments (None:
    far away); the same centres are fed to both controllers, computed from the general one."""

    def __init__(self) -> None:
        self.clearance, self.anchors = None, []

    def set(self, seed: int, clearance) -> None:
        rng = np.random.default_rng(seed)
        self.clearance = clearance
        self.anchors = [(int(rng.integers(7)), rng.uniform(), rng.normal(size=3)) for _ in range(3)]

    def centres(self, arm) -> np.ndarray:
        if self.clearance is None:
            return FAR
        ends = np.array([p.mean[0, :3] for p in arm.segment_points])
        samples = (ends[:-1, None] + np.linspace(0, 1, 9)[None, :, None] * (ends[1:] - ends[:-1])[:, None]).reshape(-1, 3)
        centres = []
        for a, s, d in self.anchors:
            anchor, direction = ends[a] + s * (ends[a + 1] - ends[a]), d / np.linalg.norm(d)
            offset = RADIUS + self.clearance
            # no segment nearer than `clearance` (the anchor's is the nearest, or the sphere moves out)
            while np.min(np.linalg.norm(samples - (anchor + offset * direction), axis=1)) < RADIUS + self.clearance:
                offset += 0.01
            centres.append(anchor + offset * direction)
        return np.array(centres)


class MovingBoxes:
    """Cubes where the spheres would be, each inside its sphere's ball (half extent RADIUS / sqrt 3,
    a fixed random orientation), so never nearer to the arm than the sphere: the box query's path."""

    def __init__(self) -> None:
        rotations = np.array([np.linalg.qr(np.random.default_rng(k).normal(size=(3, 3)))[0] for k in range(3)])
        self.boxes = BoxObstacles(FAR, np.full((3, 3), RADIUS / np.sqrt(3.0)), rotations)

    def move(self, centres: np.ndarray) -> None:
        self.boxes = BoxObstacles(centres, self.boxes.halves, self.boxes.rotations)

    def current(self) -> BoxObstacles:
        return self.boxes


class MovingEllipsoids:
    """Ellipsoids (the perception map's query, EllipsoidObstacles) where the spheres would be, semi-axes
    RADIUS x (1, 0.7, 0.5) inside the sphere's ball: the path of a query with no compiled twin."""

    FACTOR = 2.0

    def __init__(self) -> None:
        axes = (RADIUS / self.FACTOR * np.array([1.0, 0.7, 0.5])) ** 2
        self.covariances = np.array([np.diag(np.roll(axes, k)) for k in range(3)])
        self.move(FAR)

    def move(self, centres: np.ndarray) -> None:
        self.ellipsoids = EllipsoidObstacles(centres, self.covariances, self.FACTOR)

    def current(self) -> EllipsoidObstacles:
        return self.ellipsoids


def acting_repulsors(controller) -> int:
    return sum(force.active for factor in controller.graph.factors.values()
               for force, *_ in getattr(factor, "forces", ()) if isinstance(force, SegmentRepulsor))


def assert_same(general, fused, out_general, out_fused) -> None:
    np.testing.assert_allclose(out_fused, out_general, rtol=0, atol=1e-9)
    g, f = general.handles.arm, fused.handles.arm
    for a, b in zip(g.thetas + g.links + [g.ee], f.thetas + f.links + [f.ee]):
        np.testing.assert_allclose(b.mean, a.mean, rtol=0, atol=1e-9)


def run(build, root: str, changes, whole_body: bool, source=None) -> int:
    """The two paths side by side for TICKS ticks; returns the ticks with a repulsor acting.
    source: the obstacle source's class (default spheres), one for each path."""
    sources = [source() if source else MovingSpheres(FAR, np.full(3, RADIUS)) for _ in range(2)]
    general, fused = (build(FlowParams(fused=f), source) for f, source in zip((False, True), sources))
    q, velocity, wheels, pose = np.zeros(7), np.zeros(7), np.zeros(2), np.zeros(3)
    observe = lambda: ({"joint": q, "joint_vel": velocity, "wheel_pos": wheels, "base_pose": pose,   # noqa: E731
                        "is_holding": np.zeros(1)} if whole_body else {"joint": q, "joint_vel": velocity})
    for controller in (general, fused):
        controller.reset(observe())
    by_tick: dict[int, list] = {}
    for tick, item in changes:
        by_tick.setdefault(tick, []).append(item)
    apply(general, sources[0], ("goal", 7), root)
    apply(fused, sources[1], ("goal", 7), root)
    spheres, acting = SphereSchedule(), 0
    for tick in range(TICKS):
        for item in by_tick.get(tick, []):
            if item[0] == "spheres":
                spheres.set(*item[1:])
                continue
            for controller, source in zip((general, fused), sources):
                apply(controller, source, item, root)
        centres = spheres.centres(general.handles.arm)
        for source in sources:
            source.move(centres)
        out_general, out_fused = general.step(observe()), fused.step(observe())
        assert_same(general, fused, out_general, out_fused)
        acting += acting_repulsors(general) > 0
        command = out_general[2:9]
        if whole_body:
            from robots.base_drive import wheel_increments
            forward, turn = out_general[0], out_general[1]
            new = pose + np.array([forward * np.cos(pose[2]), forward * np.sin(pose[2]), turn]) / 30.0
            wheels = wheels + np.array(wheel_increments(*pose, *new))
            pose = new
        q, velocity = q + command / 30.0, command
    return acting


def chain_of(name: str):
    model, data, ee, root = compiled(name)
    return extract_chain(model, ee, root=root, data=data)


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=schedule)
def test_fused_arm_equals_general_under_random_changes(changes):
    chain = chain_of("fetch")
    build = lambda flow, spheres: standalone_arm(chain, obstacles=spheres, flow=flow,   # noqa: E731
                                                 arm=ArmParams(velocity_precision=1e-4))
    run(build, "arm", changes, whole_body=False)


@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=schedule)
def test_fused_whole_body_equals_general_under_random_changes(changes):
    from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
    chain = chain_of("fetch")
    geometry = BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(chain.root_pos), tuple(chain.root_quat))
    build = lambda flow, spheres: standalone_whole_body(chain, geometry, obstacles=spheres, flow=flow)  # noqa: E731
    run(build, "wb.arm", changes, whole_body=True)


def test_a_replaced_proprioceptive_precision_reaches_both_paths():
    """`factor.pi = new` (not an edit in place) between ticks: the general path's linearisation
    and the fused kernels read the same new precisions."""
    chain = chain_of("fetch")
    build = lambda flow, spheres: standalone_arm(chain, obstacles=spheres, flow=flow,   # noqa: E731
                                                 arm=ArmParams(velocity_precision=1e-4))
    run(build, "arm", [(20, ("proprio", 10.0, False)), (150, ("proprio", 0.3, False))], whole_body=False)


SHAPE_CHANGES = [(10, ("spheres", 3, 0.08)), (60, ("max_speed", 0.1)), (110, ("spheres", 5, 0.11)),
               (150, ("goal", 11)), (200, ("spheres", 8, 0.08)), (260, ("spheres", 0, None))]


@pytest.mark.parametrize("source", [MovingBoxes, MovingEllipsoids])
def test_fused_paths_equal_general_with_other_obstacle_shapes_near_the_arm(source):
    """Boxes take their own compiled query (models.haif.obstacle_queries.refresh_box_segments and
    boxes_within), ellipsoids the query's own `nearest` and then the compiled choice (refresh_from):
    they appear beside the arm's segments, follow it, move and leave, for the arm and the whole
    body; the repulsors act on a good share of the ticks."""
    from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
    chain = chain_of("fetch")
    geometry = BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(chain.root_pos), tuple(chain.root_quat))
    arm = lambda flow, obstacles: standalone_arm(chain, obstacles=obstacles, flow=flow,   # noqa: E731
                                                 arm=ArmParams(velocity_precision=1e-4))
    whole = lambda flow, obstacles: standalone_whole_body(chain, geometry, obstacles=obstacles, flow=flow)  # noqa: E731
    assert run(arm, "arm", SHAPE_CHANGES, whole_body=False, source=source) > 100
    assert run(whole, "wb.arm", SHAPE_CHANGES, whole_body=True, source=source) > 100
