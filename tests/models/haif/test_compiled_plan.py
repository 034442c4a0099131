"""The fused plan of a controller level (its factor kinds lowered into the Gauss-Newton system,
models.haif.lowerings) computes what the general rules compute (arm and whole body, goals
changing between ticks); a factor without a lowering runs general in the same system; obstacle
repulsors, declared from the start, lower too and act once an obstacle comes within their range."""
from __future__ import annotations

import numpy as np
import pytest

from arms import compiled
from fg_engine import Gaussian
from fg_engine.continuous import Constant, GaussianFactor, GaussNewtonFlow
from fg_engine.continuous.fused_flow import FusedGaussNewton
from models.goals import GoalGains, GoalSet
from models.haif.arm import ArmParams
from models.haif.obstacle_force import SegmentRepulsor
from models.haif.schedule import FlowParams
from models.haif.standalone import standalone_arm, standalone_whole_body
from models.haif.whole_body import BaseGeometry
from models.obstacles import MovingSpheres
from robots.chain import extract_chain


def switch(controller):
    """The running Gaussian rule of the controller's level (an ObstacleSwitch)."""
    return controller.scheduler.running_rules(controller.handles.level)[Gaussian]


def far_rule(controller):
    controller.scheduler.plan()
    return switch(controller).far


@pytest.mark.parametrize("name", ["fetch", "skewed"])
def test_fused_plan_equals_general_flow(name):
    model, data, ee, root = compiled(name)
    chain = extract_chain(model, ee, root=root, data=data)
    general, fused = (standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4), flow=FlowParams(fused=f))
                      for f in (False, True))
    assert isinstance(far_rule(fused), FusedGaussNewton) and isinstance(far_rule(general), GaussNewtonFlow)
    assert not far_rule(fused).general                      # every factor of the arm lowers
    q = np.zeros(7)
    target = general.handles.ee_position(np.array([0.5, 0.3, 0.2, -0.6, 0.1, 0.7, 0.2]))
    for controller in (general, fused):
        controller.reset({"joint": q})
        controller.write_goal(GoalSet(ee_position=target, joints=np.full(7, 0.1), gains=GoalGains(joints=0.3)))
    velocity = np.zeros(7)
    for tick in range(25):
        if tick == 15:                                          # goals switch mid-run: the plan follows
            for controller in (general, fused):
                controller.write_goal(GoalSet(ee_position=target))
        command = general.step({"joint": q, "joint_vel": velocity})[2:9]
        np.testing.assert_allclose(fused.step({"joint": q, "joint_vel": velocity})[2:9], command, atol=1e-10)
        arm_g, arm_f = general.handles.arm, fused.handles.arm
        for a, b in zip(arm_g.links + [arm_g.ee], arm_f.links + [arm_f.ee]):
            np.testing.assert_allclose(b.mean, a.mean, atol=1e-10)
        q, velocity = q + command / 30.0, command


def test_a_factor_without_lowering_runs_general_beside_the_lowered_ones():
    """A Gaussian prior on theta0 through a Constant function (no lowering): the level runs mixed,
    that factor on the general path in the same system, and equals the general rules."""
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    controllers = [standalone_arm(chain, flow=FlowParams(fused=f)) for f in (False, True)]
    for controller in controllers:
        theta = controller.handles.arm.thetas[0]
        controller.graph.add_factor(GaussianFactor("extra_prior", theta, (), Constant([0.4]),
                                                   5.0, level="arm"))
    general, fused = controllers
    q, velocity = np.zeros(7), np.zeros(7)
    target = general.handles.ee_position(np.full(7, 0.2))
    for controller in controllers:
        controller.reset({"joint": q})
        controller.write_goal(GoalSet(ee_position=target))
    for _ in range(20):
        command = general.step({"joint": q, "joint_vel": velocity})
        np.testing.assert_allclose(fused.step({"joint": q, "joint_vel": velocity}), command, rtol=0, atol=1e-10)
        q, velocity = q + command[2:9] / 30.0, command[2:9]
    plan = far_rule(fused)
    assert [f.name for f in plan.general] == ["extra_prior"]
    assert fused.handles.arm.thetas[0].mean[0, 0] == pytest.approx(general.handles.arm.thetas[0].mean[0, 0], abs=1e-10)


def test_fused_whole_body_plan_equals_general_flow():
    """Base, arm-root coupling, base goal (facing), wheels' rest prior and both actions, fused
    and general, fed the same kinematically integrated state."""
    from robots.base_drive import wheel_increments
    from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION

    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    geometry = BaseGeometry(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(chain.root_pos), tuple(chain.root_quat))
    general, fused = (standalone_whole_body(chain, geometry, flow=FlowParams(fused=f)) for f in (False, True))
    assert isinstance(far_rule(fused), FusedGaussNewton) and not far_rule(fused).general
    q, wheels, pose = np.zeros(7), np.zeros(2), np.zeros(3)
    obs = lambda: {"joint": q, "joint_vel": velocity, "wheel_pos": wheels, "base_pose": pose,   # noqa: E731
                   "is_holding": np.zeros(1)}
    velocity = np.zeros(7)
    for controller in (general, fused):
        controller.reset(obs())
        controller.write_goal(GoalSet(ee_position=[1.8, 0.6, 0.7]))
    for tick in range(30):
        if tick == 12:                                   # switch to a Move-style goal: base + arm held
            for controller in (general, fused):
                controller.write_goal(GoalSet(base_position=[0.5, 1.5], face_goal=True, joints=q))
        out_general = general.step(obs())
        out_fused = fused.step(obs())
        np.testing.assert_allclose(out_fused, out_general, atol=1e-9)
        forward, turn, velocity = out_general[0], out_general[1], out_general[2:9]
        new = pose + np.array([forward * np.cos(pose[2]), forward * np.sin(pose[2]), turn]) / 30.0
        wheels = wheels + np.array(wheel_increments(*pose, *new))
        pose, q = new, q + velocity / 30.0
    g, f = general.handles, fused.handles
    for a, b in zip([g.pose, g.wheels, g.arm.root, g.arm.ee], [f.pose, f.wheels, f.arm.root, f.arm.ee]):
        np.testing.assert_allclose(b.mean, a.mean, atol=1e-9)


def test_obstacle_port_switches_to_the_short_step_only_in_range_and_follows_a_moving_sphere():
    """One controller, never rebuilt: a sphere far away leaves the long step running and the
    repulsion zero; moved onto the arm's path through the port's source, the level takes the
    short step, still fused, and the ee belief is pushed (its velocity differs from the
    obstacle-free twin's)."""
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    spheres = MovingSpheres(np.array([[10.0, 10.0, 10.0]]), np.array([0.07]))
    params = dict(arm=ArmParams(velocity_precision=1e-4, ee_max_speed=0.2))
    with_sphere, free = standalone_arm(chain, obstacles=spheres, **params), standalone_arm(chain, **params)
    q = np.zeros(7)
    target = free.handles.ee_position(np.array([0.8, 0, 0, 0, 0, 0, 0]))
    for controller in (with_sphere, free):
        controller.reset({"joint": q})
        controller.write_goal(GoalSet(ee_position=target))
    obs = {"joint": q, "joint_vel": np.zeros(7)}
    np.testing.assert_array_equal(with_sphere.step(obs), free.step(obs))        # far: identical, fused
    rule = switch(with_sphere)
    assert not rule.last_near and isinstance(rule.near, FusedGaussNewton)
    ee_now = with_sphere.handles.arm.ee.mean[0, :3].copy()
    spheres.move(ee_now[None] + [[0.0, 0.0, 0.1]])                             # 0.1 m above the ee belief
    pushed, plain = with_sphere.step(obs), free.step(obs)
    assert rule.last_near
    repulsor = with_sphere.graph.factors["arm.ee_dynamics"].forces[1][0]
    assert repulsor.active and np.linalg.norm(repulsor.point - spheres.current().centres[0]) < 0.1
    assert np.abs(pushed - plain).max() > 1e-6
    # the push points away from the sphere: the ee belief ends lower than the free twin's
    assert with_sphere.handles.arm.ee.mean[0, 2] < free.handles.arm.ee.mean[0, 2]
    # moved away again, the long step runs and no repulsor is left active behind it (the
    # factors' own energies then read what the fused plan solves: no stale push)
    spheres.move(np.array([[10.0, 10.0, 10.0]]))
    with_sphere.step(obs)
    assert not rule.last_near
    dynamics = [f for f in with_sphere.graph.factors.values() if f.name.startswith("arm.") and "dynamics" in f.name]
    assert not any(force.active for f in dynamics for force, _, _ in f.forces if isinstance(force, SegmentRepulsor))


def test_replaced_function_and_full_precision_fall_back_to_the_factors_own_linearization():
    """Mid-run, one g_e factor gets a new OffsetJoint (another offset) and another a full
    precision matrix: the fused plan linearises those two through the factors themselves from
    then on and still equals the general rules."""
    from fg_engine.continuous import Precision
    from models.haif.kinematic_functions import OffsetJoint
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    controllers = [standalone_arm(chain, flow=FlowParams(fused=f)) for f in (False, True)]
    q, velocity = np.zeros(7), np.zeros(7)
    target = controllers[0].handles.ee_position(np.full(7, 0.25))
    for controller in controllers:
        controller.reset({"joint": q})
        controller.write_goal(GoalSet(ee_position=target))
    for tick in range(20):
        if tick == 5:
            for controller in controllers:
                factor = controller.graph.factors["arm.g_e2"]
                old = factor.function
                factor.function = OffsetJoint(old.offset_pos + [0.0, 0.02, 0.0], old.offset_quat, old.axis)
                full = np.diag(np.full(7, 100.0))
                full[0, 1] = full[1, 0] = 20.0
                controller.graph.factors["arm.g_e4"].precision = Precision(full, 7, "arm.g_e4")
        command = controllers[0].step({"joint": q, "joint_vel": velocity})
        np.testing.assert_allclose(controllers[1].step({"joint": q, "joint_vel": velocity}), command, rtol=0, atol=1e-10)
        q, velocity = q + command[2:9] / 30.0, command[2:9]
    pose_group = far_rule(controllers[1]).groups[0]
    names = [f.name for f, on in zip(pose_group.factors, pose_group.enabled) if not on]
    assert names == ["arm.g_e2", "arm.g_e4"]


def test_the_segment_state_the_plan_writes_directly_is_no_counted_parameter():
    """DynamicsGroup._segment_state writes s, point, inside and normal into the repulsors' own
    dicts, past the counting __setattr__: none of them may be a parameter a plan reads."""
    from models.haif.obstacle_force import SegmentRepulsor
    assert not {"s", "point", "inside", "normal"} & SegmentRepulsor.parameters


def test_the_switch_samples_its_segments_from_the_layout_as_along_segments_does_bit_for_bit():
    from fg_engine.continuous.layout import LevelLayout
    from fg_engine.variables import Gaussian
    from models.haif.obstacle_queries import along_segments, segment_samples
    rng = np.random.default_rng(5)
    poses = [Gaussian(f"p{k}", dim=7, order=2, mean=rng.normal(size=(2, 7))) for k in range(6)]
    layout = LevelLayout([Gaussian("other", dim=3)] + poses)
    offsets = np.array([layout.offset(p) for p in poses], np.int64)
    fractions = np.linspace(0.0, 1.0, 9)
    compiled = segment_samples(layout.X, offsets[:-1].copy(), offsets[1:].copy(), fractions)
    assert compiled.tobytes() == along_segments(poses, fractions).tobytes()
