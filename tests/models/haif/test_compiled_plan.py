"""The fused compiled plan of the arm level computes exactly what the general rules compute."""
from __future__ import annotations

import numpy as np
import pytest

from arms import compiled
from fg_engine.errors import ModelError
from models.haif.arm import ArmParams
from models.haif.compiled import CompiledArmFlow
from models.haif.controller import ArmController, FlowParams
from models.obstacles import SphereObstacles
from robots.chain import extract_chain


@pytest.mark.parametrize("name", ["fetch", "skewed"])
def test_fused_plan_equals_general_flow(name):
    model, data, ee, root = compiled(name)
    chain = extract_chain(model, ee, root=root, data=data)
    general, fused = (ArmController(chain, ArmParams(velocity_precision=1e-4), FlowParams(fused=f)) for f in (False, True))
    assert any(isinstance(rule, CompiledArmFlow) for rule in fused.graph.level("haif").rules.values())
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
    rule = CompiledArmFlow(controller.arm, 100.0, 2)
    with pytest.raises(ModelError, match="no lowering for factor 'arm.link_dynamics0'"):
        rule._build(controller.graph, controller.graph.level("haif"))
