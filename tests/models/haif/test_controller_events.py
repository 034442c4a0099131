"""The arm controller's level reports "goal reached" upward after N ticks within the threshold."""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from arms import compiled
from models.haif.arm import ArmParams
from models.haif.controller import ArmController
from models.haif.events import add_goal_reached
from robots.chain import extract_chain


def test_goal_reached_event_after_n_ticks_under_threshold():
    model, data, ee, root = compiled("offset")
    chain = extract_chain(model, ee, root=root, data=data)
    qpos = model.jnt_qposadr[[model.joint(n).id for n in chain.names]]
    body = model.body(ee).id
    controller = ArmController(chain, ArmParams(velocity_precision=1e-4))
    add_goal_reached(controller, "reached", threshold=0.02, ticks=6)
    q = np.zeros(7)
    data.qpos[qpos] = [0.3, 0.4, -0.2, -0.8, 0.2, 0.9, 0.1]
    mujoco.mj_forward(model, data)
    target = data.xpos[body].copy()
    controller.reset(q)
    controller.set_ee_goal(target)
    velocity, under, fired = np.zeros(7), 0, []
    for tick in range(300):
        data.qpos[qpos] = q
        mujoco.mj_forward(model, data)
        under = under + 1 if np.linalg.norm(data.xpos[body] - target) < 0.02 else 0
        velocity = controller.step(q, velocity)
        fired += [(tick, under) for event in controller.events if event.modality == "reached"]
        q = q + velocity / 30.0
    assert len(fired) == 1 and fired[0][1] == 6
