"""Two controllers declared into one graph (the caller names each level and port prefix), ticked
by one scheduler: each reaches its own target, judged by MuJoCo's own kinematics, and neither
sees the other's ports or action variables."""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from arms import compiled
from fg_engine import Graph, Scheduler
from models.binding import ActionReader, ObservationBinding, SensorPort
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.fixed_arm import declare_arm
from robots.chain import extract_chain


def test_two_arms_in_one_graph_reach_their_own_targets():
    arms = {}
    graph = Graph("two_arms")
    for prefix, name in (("left", "offset"), ("right", "skewed")):
        model, data, ee, root = compiled(name)
        chain = extract_chain(model, ee, root=root, data=data)
        handles = declare_arm(graph, f"{prefix}_arm", prefix, chain, arm=ArmParams(velocity_precision=1e-4))
        qpos = model.jnt_qposadr[[model.joint(n).id for n in chain.names]]
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee)
        body = model.body(ee).id if site < 0 else -1

        def ee_at(q, model=model, data=data, qpos=qpos, site=site, body=body):
            data.qpos[qpos] = q
            mujoco.mj_forward(model, data)
            return (data.site_xpos[site] if site >= 0 else data.xpos[body]).copy()
        arms[prefix] = dict(handles=handles, ee_at=ee_at, target=ee_at(np.array([0.3, 0.4, -0.2, -0.8, 0.2, 0.9, 0.1])))
    left, right = arms["left"]["handles"], arms["right"]["handles"]
    assert set(vars(left.ports).values()).isdisjoint(vars(right.ports).values())
    assert left.actions.arm != right.actions.arm and left.events.goal_reached == "left.goal_reached"
    scheduler = Scheduler(graph)
    # one observation dict for both: each controller's port reads its own keys
    binding = ObservationBinding(graph, [SensorPort((f"{p}_joint", f"{p}_joint_vel"), arms[p]["handles"].ports.joints)
                                         for p in arms])
    readers = {p: ActionReader(graph, arms[p]["handles"].actions) for p in arms}
    state = {p: (np.zeros(7), np.zeros(7)) for p in arms}
    for p, arm in arms.items():
        arm["handles"].reset({"joint": np.zeros(7)})
        arm["handles"].write_goal(GoalSet(ee_position=arm["target"]))
    reached = {p: None for p in arms}
    for tick in range(300):
        binding.feed({f"{p}_{k}": v for p, (q, dq) in state.items() for k, v in (("joint", q), ("joint_vel", dq))})
        for event in scheduler.step():
            prefix = event.modality.split(".")[0]
            if event.modality.endswith("goal_reached") and reached[prefix] is None:
                reached[prefix] = tick
        for p in arms:
            velocity = readers[p].read()[2:9]
            state[p] = (state[p][0] + velocity / 30.0, velocity)
    for p, arm in arms.items():
        assert reached[p] is not None
        assert np.linalg.norm(arm["ee_at"](state[p][0]) - arm["target"]) < 0.02
