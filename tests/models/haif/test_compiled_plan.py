"""The fused compiled plan of the arm level computes exactly what the general rules compute."""
from __future__ import annotations

import numpy as np
import pytest

from arms import compiled
from fg_engine.errors import ModelError
from models.haif.arm import ArmParams
from models.haif.compiled import CompiledFlow
from models.haif.controller import ArmController, FlowParams
from models.obstacles import SphereObstacles
from robots.chain import extract_chain


@pytest.mark.parametrize("name", ["fetch", "skewed"])
def test_fused_plan_equals_general_flow(name):
    model, data, ee, root = compiled(name)
    chain = extract_chain(model, ee, root=root, data=data)
    general, fused = (ArmController(chain, ArmParams(velocity_precision=1e-4), FlowParams(fused=f)) for f in (False, True))
    assert any(isinstance(rule, CompiledFlow) for rule in fused.graph.level("haif").rules.values())
    q = np.zeros(7)
    target = general.ee_position(np.array([0.5, 0.3, 0.2, -0.6, 0.1, 0.7, 0.2]))
    for controller in (general, fused):
        controller.reset(q)
        controller.set_ee_goal(target)
        controller.set_joint_goal(np.full(7, 0.1), gain=0.3)
    velocity = np.zeros(7)
    for tick in range(25):
        if tick == 15:                                          # goals switch mid-run: the plan follows
            for controller in (general, fused):
                controller.set_joint_goal(None)
        command = general.step(q, velocity)
        np.testing.assert_allclose(fused.step(q, velocity), command, atol=1e-10)
        for a, b in zip(general.arm.links + [general.arm.ee], fused.arm.links + [fused.arm.ee]):
            np.testing.assert_allclose(b.mean, a.mean, atol=1e-10)
        q, velocity = q + command / 30.0, command


def test_fused_plan_refuses_factors_it_cannot_lower():
    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    spheres = SphereObstacles(np.zeros((1, 3)), np.ones(1))
    controller = ArmController(chain, flow=FlowParams(fused=False), obstacles=spheres)
    arm = controller.arm
    rule = CompiledFlow([arm.root] + [v for pair in zip(arm.thetas, arm.links) for v in pair] + [arm.ee], 100.0, 2)
    with pytest.raises(ModelError, match="no lowering for factor 'arm.link_dynamics0'"):
        rule._build(controller.graph, controller.graph.level("haif"))


def test_fused_whole_body_plan_equals_general_flow():
    """Base, arm-root coupling, base goal (facing), wheels' rest prior and both actions, fused
    and general, fed the same kinematically integrated state."""
    from models.haif.whole_body import BaseParams, WholeBodyController
    from robots.base_drive import wheel_increments
    from robots.fetch import WHEEL_RADIUS, WHEEL_SEPARATION

    model, data, ee, root = compiled("fetch")
    chain = extract_chain(model, ee, root=root, data=data)
    base = BaseParams(WHEEL_RADIUS, WHEEL_SEPARATION, tuple(chain.root_pos), tuple(chain.root_quat))
    general, fused = (WholeBodyController(chain, base, ArmParams(ee_max_speed=0.3), FlowParams(fused=f))
                      for f in (False, True))
    assert any(isinstance(rule, CompiledFlow) for rule in fused.graph.level("haif").rules.values())
    q, wheels, pose = np.zeros(7), np.zeros(2), np.zeros(3)
    for controller in (general, fused):
        controller.reset(q, wheels, pose)
        controller.set_ee_goal(np.array([1.8, 0.6, 0.7]))
    velocity = np.zeros(7)
    for tick in range(30):
        if tick == 12:                                   # switch to a Move-style goal: base + arm held
            for controller in (general, fused):
                controller.set_ee_goal(None)
                controller.set_joint_goal(q)
                controller.set_base_goal(0.5, 1.5)
        out_general = general.step(q, velocity, wheels, pose)
        out_fused = fused.step(q, velocity, wheels, pose)
        np.testing.assert_allclose(out_fused[:2], out_general[:2], atol=1e-9)
        np.testing.assert_allclose(out_fused[2], out_general[2], atol=1e-9)
        forward, turn, velocity = out_general
        new = pose + np.array([forward * np.cos(pose[2]), forward * np.sin(pose[2]), turn]) / 30.0
        wheels = wheels + np.array(wheel_increments(*pose, *new))
        pose, q = new, q + velocity / 30.0
    for a, b in zip([general.pose, general.wheels, general.arm.root, general.arm.ee],
                    [fused.pose, fused.wheels, fused.arm.root, fused.arm.ee]):
        np.testing.assert_allclose(b.mean, a.mean, atol=1e-9)
