"""The HAIF plans call their kernels with the prototypes fg_engine.precompile compiles ahead.

In a fresh process: the arm level and the whole body (free, then with spheres near the arm's path,
so the near and far plans both run) tick a few times; every prototyped kernel of their plans must
then hold its prototype's overload and no other (a call with other argument types would have
compiled a second one, and the parallel compile would have been wasted); so must the kernels the
declarations add to their levels (the velocity box, the ee pose).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, "examples/benchmarks")
import mujoco
import haif_step
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.standalone import standalone_arm
from robots.chain import extract_chain
from robots.fetch import fetch_spec
model = fetch_spec().compile()
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
arm = standalone_arm(extract_chain(model, "ee", root="torso_lift_link", data=data), arm=ArmParams(velocity_precision=1e-4))
arm.reset({"joint": np.zeros(7)})
arm.write_goal(GoalSet(ee_position=np.array([0.6, 0.2, 1.0])))
for _ in range(3):
    arm.step({"joint": np.zeros(7), "joint_vel": np.zeros(7)})
plans = [arm]
free = {}
haif_step.time_whole_body(5, record=free, plans=plans)
haif_step.time_whole_body(5, source=haif_step.path_spheres(free["path"], seed=0), plans=plans)
rows = []
for controller in plans:
    for level in controller.graph.levels_top_down():
        rules = controller.scheduler.running_rules(level.name).values()
        for kernel in level.kernels + [kernel for rule in rules for kernel in rule.compiled_kernels()]:
            rows.append([kernel.py_func.__name__, kernel.prototype in kernel.overloads, len(kernel.overloads)])
print(json.dumps(rows))
"""


def test_the_arm_and_whole_body_plans_call_their_kernels_with_their_prototypes() -> None:
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, cwd=ROOT, check=True)
    rows = json.loads(done.stdout.strip().splitlines()[-1])
    assert {name for name, _, _ in rows} == {"implicit_update", "pose_terms", "drive_terms", "dynamics_terms",
                                             "factor_activity", "proprio_terms", "proprio_action",
                                             "_write_box", "chain_ee_pose", "base_chain_ee_pose"}
    assert all(has and count == 1 for _, has, count in rows), rows
