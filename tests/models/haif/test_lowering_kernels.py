"""Each lowered kind writes into the Gauss-Newton system exactly what its factor's own
`linearize` (checked against finite differences by tests/fg_engine/jacobian_harness.py) gives,
placed as GaussNewtonFlow places it, and nothing outside the entries the plan declares to its
sparse LU: per factor, at random beliefs, goals with coupling and saturation, joint limits in
range and obstacle repulsors acting. And the compiled sphere query
returns SphereObstacles.nearest's numbers bit for bit, the compiled box query BoxObstacles.nearest's
to 1e-12 (points inside boxes included), and the obstacle switch's one-call sphere range check the
answer of the sampled segments' nearest distances."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings, strategies as st

from arms import compiled
from fg_engine import Gaussian
from fg_engine.continuous.fused_flow import place_linearization
from fg_engine.continuous.sparse_lu import mark_block
from models.goals import GoalSet
from models.haif.obstacle_queries import box_nearest, boxes_within, segment_samples, sphere_nearest, spheres_within
from models.haif.standalone import standalone_whole_body
from models.haif.whole_body import BaseGeometry
from models.obstacles import BoxObstacles, MovingSpheres, SphereObstacles
from robots.chain import extract_chain


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), count=st.integers(0, 25))
def test_compiled_sphere_query_equals_sphere_obstacles(seed, count):
    rng = np.random.default_rng(seed)
    spheres = SphereObstacles(rng.normal(size=(count, 3)), rng.uniform(0.0, 0.3, count))
    points = rng.normal(size=(40, 3))
    expected, got = spheres.nearest(points), sphere_nearest(points, spheres.centres, spheres.radii)
    np.testing.assert_array_equal(got[0], expected[0])
    np.testing.assert_array_equal(got[1], expected[1])


#: a range check's random case: obstacle count, reach, whether a pose entry is NaN
RANGE_CASES = dict(seed=st.integers(0, 2 ** 32 - 1), count=st.integers(0, 25),
                   reach=st.sampled_from([0.0, 0.05, 0.3, 1.0, 3.0]), nan=st.booleans())


def _seven_segments(rng, nan: bool):
    """X of 8 random 7-entry poses (one entry NaN if `nan`), the X offsets of the 7 segments'
    ends and the 9 sample fractions the obstacle switch uses."""
    X = rng.normal(size=7 * 8)
    if nan:
        X[rng.integers(0, X.size)] = np.nan
    ends = np.arange(8) * 7
    return X, ends[:-1].copy(), ends[1:].copy(), np.linspace(0.0, 1.0, 9)


@settings(max_examples=60, deadline=None)
@given(**RANGE_CASES)
def test_sphere_range_check_equals_the_minimum_of_the_sampled_distances(seed, count, reach, nan):
    rng = np.random.default_rng(seed)
    X, own, other, fractions = _seven_segments(rng, nan)
    spheres = SphereObstacles(rng.normal(size=(count, 3)), rng.uniform(0.0, 0.3, count))
    distance, _ = sphere_nearest(segment_samples(X, own, other, fractions), spheres.centres, spheres.radii)
    expected = bool(np.min(distance) < reach)
    assert spheres_within(X, own, other, fractions, spheres.centres, spheres.radii, reach) is expected


@settings(max_examples=60, deadline=None)
@given(**RANGE_CASES)
def test_box_range_check_equals_numpy_on_the_segment_samples(seed, count, reach, nan):
    """boxes_within against BoxObstacles.nearest (numpy) on the samples computed with numpy."""
    rng = np.random.default_rng(seed)
    X, own, other, fractions = _seven_segments(rng, nan)
    rotations = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(count)]).reshape(-1, 3, 3)
    boxes = BoxObstacles(rng.normal(size=(count, 3)) * 2.0, rng.uniform(0.05, 0.4, (count, 3)), rotations)
    start, end = X[own[:, None] + np.arange(3)], X[other[:, None] + np.arange(3)]
    samples = (start[:, None] + fractions[None, :, None] * (end - start)[:, None]).reshape(-1, 3)
    expected = bool(np.min(boxes.nearest(samples)[0]) < reach)
    assert boxes_within(X, own, other, fractions, boxes.centres, boxes.halves, boxes.rotations, reach) is expected


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), count=st.integers(0, 25), spread=st.sampled_from([1.0, 10.0]))
def test_compiled_box_query_equals_box_obstacles(seed, count, spread):
    """spread 10: boxes far apart, so most are passed over by their bounding sphere; a copy of
    the first box ties with it (the first of equals is chosen, as numpy's argmin does)."""
    rng = np.random.default_rng(seed)
    rotations = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(count)]).reshape(-1, 3, 3)
    centres, halves = rng.normal(size=(count, 3)) * spread, rng.uniform(0.05, 0.6, (count, 3))
    if count > 1:
        centres[-1], halves[-1], rotations[-1] = centres[0], halves[0], rotations[0]
    boxes = BoxObstacles(centres, halves, rotations)
    points = rng.normal(size=(60, 3)) * 0.8 * spread
    expected, got = boxes.nearest(points), box_nearest(points, boxes.centres, boxes.halves, boxes.rotations)
    np.testing.assert_allclose(got[0], expected[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[1], expected[1], rtol=0, atol=1e-12)


def _controller():
    from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    geometry = BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(chain.root_pos), tuple(chain.root_quat))
    spheres = MovingSpheres(np.full((2, 3), 20.0), np.full(2, 0.05))
    return standalone_whole_body(chain, geometry, obstacles=spheres), spheres


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_every_lowered_factor_writes_its_own_linearization(seed):
    rng = np.random.default_rng(seed)
    controller, spheres = _controller()
    q = rng.uniform(-1.0, 1.0, 7)
    obs = {"joint": q, "joint_vel": rng.normal(size=7) * 0.2, "wheel_pos": rng.normal(size=2),
           "base_pose": rng.normal(size=3), "is_holding": np.zeros(1)}
    controller.reset(obs)
    controller.write_goal(GoalSet(ee_position=rng.normal(size=3), ee_orientation=rng.normal(size=4),
                                  base_position=rng.normal(size=2), face_goal=True))
    arm = controller.handles.arm
    arm.ee_goal.max_speed = 0.05                                            # saturated
    arm.ee_goal.coupling[:3, :3] = rng.normal(scale=0.1, size=(3, 3))
    arm.joint_goals[2].gain, arm.joint_goals[2].setpoint[0] = 0.7, 0.2
    limits = controller.graph.factors["wb.arm.joint_dynamics1"].forces[1][0]
    limits.gamma = 3.0                                                      # in range
    controller.step(obs)
    for belief in [controller.handles.pose, controller.handles.wheels] + arm.thetas + arm.links + [arm.ee]:
        belief.mean += rng.normal(scale=0.02, size=belief.mean.shape)    # off the fixed point
    ends = [p.mean[0, :3] for p in arm.segment_points]
    spheres.move(np.array([ends[2] + [0.0, 0.0, 0.12], 0.5 * (ends[4] + ends[5]) + [0.1, 0.0, 0.0]]))
    controller.binding.feed(obs)
    plan = controller.scheduler.running_rules(controller.handles.level)[Gaussian].far
    assert not plan.general
    for group in plan.groups:
        group.refresh()
    for factor in (f for group in plan.groups for f in group.factors):
        factor.refresh()                                                    # the general path's refresh
    acting, pattern = 0, _declared_pattern(plan)
    for group in plan.groups:
        for k, factor in enumerate(group.factors):
            n = plan.slots.size
            packed, own = (np.zeros((n, n)), np.zeros(n)), (np.zeros((n, n)), np.zeros(n))
            only = [f is factor for f in group.factors]
            _assemble_only(group, only, *packed)
            place_linearization(*own, plan.slots, factor)
            scale = max(1.0, np.abs(own[0]).max())
            np.testing.assert_allclose(packed[0], own[0], rtol=0, atol=1e-12 * scale, err_msg=factor.name)
            np.testing.assert_allclose(packed[1], own[1], rtol=0, atol=1e-12 * scale, err_msg=factor.name)
            # the sparse LU reads only the declared entries: none of the factor's may lie outside
            assert not (own[0] != 0)[~pattern].any(), factor.name
            acting += any(getattr(force, "point", None) is not None for force, _, _ in getattr(factor, "forces", ()))
    assert acting >= 2                                                      # repulsors were compared acting


def _declared_pattern(plan) -> np.ndarray:
    """The entries of H the plan's sparse LU takes this tick: its static pattern and the
    switched blocks that are on (as FusedGaussNewton._select marks them), the diagonal."""
    pattern = plan.pattern.copy()
    for group in plan.switched:
        for block, on in zip(group.switched(), group.switches()):
            if on and block is not None:
                mark_block(pattern, *block)
    np.fill_diagonal(pattern, True)
    return pattern


def _assemble_only(group, only, H, g) -> None:
    """The group's kernel with just one factor on (by its `enabled` flags, or its own list)."""
    if hasattr(group, "enabled"):
        saved = group.enabled.copy()
        group.enabled[:] = only
        group.all_enabled = True
        group.assemble(H, g)
        group.enabled[:] = saved
        return
    saved = {a: getattr(group, a) for a in ("factors", "packed") if hasattr(group, a)}
    for name, values in saved.items():
        setattr(group, name, [v for v, on in zip(values, only) if on])
    group.assemble(H, g)
    for name, values in saved.items():
        setattr(group, name, values)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), max_speed=st.sampled_from([0.05, 0.5, np.inf]))
def test_attractor_with_sources_lowered_equals_general(seed, max_speed):
    """mu* = N [x; s] + n* over two beliefs (x, s (3,), order 2), saturated or not, with a joint
    limit and a Gaussian prior that has no lowering: the fused GaussNewtonFlow (the dynamics kind
    lowered, the prior general beside it) equals the general one step for step."""
    from fg_engine import Graph, Scheduler
    from fg_engine.continuous import Attractor, Constant, DynamicsFactor, GaussianFactor, GaussNewtonFlow, \
        LimitRepulsor
    from fg_engine.lowering import Lowerings
    from models.haif.lowering_dynamics import DynamicsLowering

    results = []
    for lowered in (False, True):
        graph = Graph("attractor")
        level = graph.add_level("flow")
        x = graph.add_variable(Gaussian("x", dim=3, order=2, level="flow", mean=np.full((2, 3), 0.3)))
        s = graph.add_variable(Gaussian("s", dim=3, order=2, level="flow", mean=np.full((2, 3), -0.2)))
        goal = Attractor(3, 1.5, setpoint=np.array([0.5, -0.1, 0.2]), source_dims=(3,),
                         coupling=np.random.default_rng(seed).normal(scale=0.3, size=(3, 6)), max_speed=max_speed)
        limits = LimitRepulsor(np.full(3, -0.4), np.full(3, 0.45), 0.01, 0.3)
        graph.add_factor(DynamicsFactor("x_dynamics", x, [(goal, (s,)), (limits, ())], [1.0, 2.0, 0.5], level="flow"))
        graph.add_factor(GaussianFactor("s_prior", s, (), Constant([0.1, 0.0, -0.3]), 3.0, level="flow"))
        level.rules[Gaussian] = GaussNewtonFlow(step=0.5, iterations=2)
        scheduler = Scheduler(graph, lowerings=Lowerings().register(DynamicsFactor, DynamicsLowering()) if lowered
                              else Lowerings())
        trace = []
        for tick in range(15):
            if tick == 7:
                goal.coupling[:, 3:] *= -1.0                                   # changed in place mid-run
                goal.gain = 0.7
            scheduler.step()
            trace.append(np.concatenate([x.mean.ravel(), s.mean.ravel()]))
        rule = scheduler.running_rules("flow")[Gaussian]
        assert (type(rule).__name__ == "FusedGaussNewton") == lowered
        if lowered:
            assert [f.name for f in rule.general] == ["s_prior"]
        results.append(np.array(trace))
    np.testing.assert_allclose(results[1], results[0], rtol=0, atol=1e-12)
    assert np.abs(results[0][-1] - results[0][0]).max() > 1e-3                 # it moved
