"""Time one HAIF controller tick against one mink.solve_ik step, same arm, same task, same run.

1. The Fetch (robots.fetch) with its base fixed; the 7 arm joints from torso_lift_link to `ee`.
2. HAIF: the arm declared into a graph (models.haif.standalone.standalone_arm), one `step`:
   the observation binding, the scheduler's tick of the level (every internal gradient step, the
   action update, the events) and the action reader, driving the arm kinematically towards an
   ee position written as its goal set.
3. mink: `mink.solve_ik` for a position-only FrameTask on the `ee` site, with the arm's
   configuration and velocity limits and the other dofs frozen (DofFreezingTask), then
   `Configuration.integrate_inplace` (the same kinematic update).
4. The whole-body tick: the same `step` of the whole-body declaration on the simulated Fetch, arm
   and base together (the fused plan, every factor lowered), with no obstacle, with 20 boxes fed
   to the obstacle port but more than 3 m away (`whole_body_far_boxes_tick_ms`), with a sphere
   that stays 0.3 m beside the hand, within the obstacle range (`whole_body_obstacle_tick_ms`: the
   short step), and with 20 spheres of radius 0.05 m placed 0.1 to 0.2 m beside the hand's path
   of the obstacle-free run (`whole_body_obstacles_tick_ms`; `repulsor_ticks`: the ticks in which
   some obstacle repulsor acted).
Prints one JSON line: {"haif_update_ms", "mink_step_ms", "whole_body_tick_ms",
"whole_body_far_boxes_tick_ms", "whole_body_obstacle_tick_ms", "whole_body_obstacles_tick_ms",
...}: medians over `--rounds` repetitions (10 by default) of every timed run, interleaved (HAIF and
mink goal by goal, which first alternating; the four whole-body runs in turn): one run lasts
milliseconds, the machine's slow stretches a tenth of a second or more. With --first-tick, instead: two lines for the first arm tick of a fresh process
numba's cache in a new folder emptied and then warm: wall and CPU seconds of the whole process
(imports, the Fetch model, its chain, the declaration and one tick) and `part_s`, the arm's part:
the declaration, its reset and goal, and the first tick (every compile the arm needs happens in it;
with a second CPU, fg_engine.precompile compiles the plan's kernels side by side).

    python examples/benchmarks/haif_step.py [--ticks 300] [--seed 0] [--rounds 10] [--first-tick]
"""
from __future__ import annotations

import argparse
import json
from importlib import metadata
import os
import sys
import time

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mink
import mujoco
import numpy as np

from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.standalone import standalone_arm
from models.haif.obstacle_force import SegmentRepulsor
from models.obstacles import BoxObstacles, MovingSpheres, SphereObstacles, StaticObstacles
from robots.chain import extract_chain
from robots.fetch import ARM_JOINTS, ARM_REST, fetch_spec
from robots.haif import fetch_whole_body
from robots.robot import FetchRobot

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fresh_process import first_runs  # noqa: E402  (a sibling script)

DT = 1.0 / 30.0

FIRST_TICK = """
import json, time
wall, cpu = time.perf_counter(), time.process_time()
import robots, mujoco, numpy as np
from models.goals import GoalSet
from models.haif.arm import ArmParams
from models.haif.standalone import standalone_arm
from robots.chain import extract_chain
from robots.fetch import fetch_spec
model = fetch_spec().compile()
data = mujoco.MjData(model)
mujoco.mj_forward(model, data)
tick = time.perf_counter()
arm = standalone_arm(extract_chain(model, "ee", root="torso_lift_link", data=data), arm=ArmParams(velocity_precision=1e-4))
arm.reset({"joint": np.zeros(7)})
arm.write_goal(GoalSet(ee_position=np.array([0.6, 0.2, 1.0])))
arm.step({"joint": np.zeros(7), "joint_vel": np.zeros(7)})
print(json.dumps(dict(wall=time.perf_counter() - wall, cpu=time.process_time() - cpu,
                      part=time.perf_counter() - tick)))
"""


def median_ms(samples) -> float:
    return float(np.median(samples) * 1e3)


def targets(model, data, joints, rng, count):
    """ee positions at random arm configurations inside the limits."""
    site = model.site("ee").id
    out = []
    for _ in range(count):
        lower, upper = model.jnt_range[joints, 0], model.jnt_range[joints, 1]
        limited = model.jnt_limited[joints].astype(bool)
        q = rng.uniform(np.where(limited, lower, -np.pi), np.where(limited, upper, np.pi))
        data.qpos[model.jnt_qposadr[joints]] = q
        mujoco.mj_forward(model, data)
        out.append(data.site_xpos[site].copy())
    return out


def haif_runner(model, joints):
    """run(goal, ticks) -> per-tick seconds of the HAIF arm driving from rest to `goal`."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    chain = extract_chain(model, "ee", root="torso_lift_link", data=data)
    controller = standalone_arm(chain, arm=ArmParams(velocity_precision=1e-4))

    def run(goal, ticks):
        samples, q, velocity = [], np.zeros(7), np.zeros(7)
        controller.reset({"joint": q})
        controller.write_goal(GoalSet(ee_position=goal))
        for _ in range(ticks):
            start = time.perf_counter()
            velocity = controller.step({"joint": q, "joint_vel": velocity})[2:9]
            samples.append(time.perf_counter() - start)
            q = q + velocity * DT
        return samples
    return run


def mink_runner(model, joints):
    """run(goal, ticks) -> per-step seconds of mink.solve_ik (+ integrate) from qpos0 to `goal`."""
    configuration = mink.Configuration(model)
    task = mink.FrameTask("ee", "site", position_cost=1.0, orientation_cost=0.0, gain=1.0)
    arm_dofs = set(int(model.jnt_dofadr[j]) for j in joints)
    frozen = [d for d in range(model.nv) if d not in arm_dofs]
    freeze = mink.DofFreezingTask(model, dof_indices=frozen)
    velocity_limits = {model.joint(j).name: float(np.max(np.abs(model.actuator(f"{model.joint(j).name}_vel").ctrlrange)))
                       for j in joints}
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, velocity_limits)]

    def run(goal, ticks):
        samples = []
        configuration.update(np.array(model.qpos0))
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.identity(), goal))
        for _ in range(ticks):
            start = time.perf_counter()
            velocity = mink.solve_ik(configuration, [task], DT, solver="daqp", damping=1e-3, limits=limits,
                                     constraints=[freeze])
            configuration.integrate_inplace(velocity, DT)
            samples.append(time.perf_counter() - start)
        return samples
    return run


def time_arm_and_mink(model, joints, goals, ticks, rounds: int = 1) -> tuple[list[float], list[float]]:
    """Per-tick seconds of HAIF and of mink on the same goals, goal by goal in turn (each goal's
    HAIF ticks and its mink steps, which goes first alternating from round to round), `rounds`
    times, so that both see the same states of the machine (a turn is milliseconds, a slow stretch
    of the machine a tenth of a second or more); after one untimed warm-up goal each (numba's
    kernels loaded, caches filled)."""
    haif, peer = haif_runner(model, joints), mink_runner(model, joints)
    haif(goals[0], 5)
    peer(goals[0], 5)
    haif_samples, mink_samples, per_goal = [], [], max(1, ticks // len(goals))
    for turn in range(rounds):
        for goal in goals:
            for side in ((haif, peer) if turn % 2 == 0 else (peer, haif)):
                (haif_samples if side is haif else mink_samples).extend(side(goal, per_goal))
    return haif_samples, mink_samples


def far_boxes(count: int = 20, seed: int = 0) -> StaticObstacles:
    """`count` 0.6 m cubes 5 to 10 m ahead of the robot (never within the obstacle range)."""
    rng = np.random.default_rng(seed)
    centres = np.column_stack([rng.uniform(5, 10, count), rng.uniform(-5, 5, count), np.full(count, 0.4)])
    return StaticObstacles(BoxObstacles(centres, np.full((count, 3), 0.3), np.tile(np.eye(3), (count, 1, 1))))


def path_spheres(path: np.ndarray, count: int = 20, radius: float = 0.05, seed: int = 0) -> StaticObstacles:
    """`count` spheres 0.1 to 0.2 m (surface) beside evenly spaced points of a hand path (n, 3)."""
    rng = np.random.default_rng(seed)
    points = path[np.linspace(len(path) // 10, len(path) - 1, count).astype(int)]
    directions = rng.normal(size=(count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    centres = points + directions * (radius + rng.uniform(0.1, 0.2, size=(count, 1)))
    return StaticObstacles(SphereObstacles(centres, np.full(count, radius)))


def time_whole_body(ticks, obstacle: bool = False, source=None, record=None, plans=None) -> list[float]:
    """obstacle: a sphere kept 0.3 m beside the end effector, inside the obstacle range (so the
    level takes its short step every tick); source: another obstacle source to feed; record: a
    dict that gets the hand path ("path") and the ticks with an acting repulsor ("repulsor_ticks");
    plans: a list that gets the controller (tests read its plans)."""
    spec = fetch_spec()
    model = spec.compile()
    data = mujoco.MjData(model)
    robot = FetchRobot(model, data)
    robot.set_arm(ARM_REST)
    sphere = MovingSpheres(np.zeros((1, 3)), np.array([0.05])) if obstacle else None
    controller = fetch_whole_body(robot, obstacles=sphere or source)
    controller.write_goal(GoalSet(ee_position=np.array([2.5, 0.5, 0.75])))
    if plans is not None:
        plans.append(controller)
    samples, path, acting = [], [], 0
    repulsors = [force for factor in controller.graph.factors.values() for force, _, _ in getattr(factor, "forces", ())
                 if isinstance(force, SegmentRepulsor)]
    for _ in range(ticks):
        obs = robot.observe()
        if sphere is not None:
            sphere.move(obs["ee_pos"][None] + [[0.0, 0.3, 0.0]])
        start = time.perf_counter()
        action = controller.step(obs)
        samples.append(time.perf_counter() - start)
        robot.step(action)
        path.append(obs["ee_pos"].copy())
        acting += any(force.active for force in repulsors)
    if record is not None:
        record.update(path=np.array(path), repulsor_ticks=acting)
    return samples


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=10,
                        help="repetitions of the timed runs, interleaved (medians over all of them)")
    parser.add_argument("--first-tick", action="store_true", help="time the first arm tick of fresh processes")
    args = parser.parse_args(argv)
    if args.first_tick:
        rows = [dict(first_arm_tick=True, **run) for run in first_runs(FIRST_TICK)]
        for row in rows:
            print(json.dumps(row))
        return rows
    model = fetch_spec().compile()
    data = mujoco.MjData(model)
    joints = [model.joint(name).id for name in ARM_JOINTS]
    goals = targets(model, data, joints, np.random.default_rng(args.seed), 5)
    if args.rounds < 1:
        parser.error(f"--rounds must be at least 1, got {args.rounds}")
    haif, peer = time_arm_and_mink(model, joints, goals, args.ticks, args.rounds)
    ticks, free, crowded = min(args.ticks, 200), {}, {}
    whole, boxes, near, spheres = [], [], [], []
    for turn in range(args.rounds):           # the four whole-body runs in turn, each round
        whole += time_whole_body(ticks, record=free if turn == 0 else None)
        boxes += time_whole_body(ticks, source=far_boxes())
        near += time_whole_body(ticks, obstacle=True)
        spheres += time_whole_body(ticks, source=path_spheres(free["path"], seed=args.seed),
                                   record=crowded if turn == 0 else None)
    result = {"haif_update_ms": median_ms(haif), "mink_step_ms": median_ms(peer), "whole_body_tick_ms": median_ms(whole),
              "whole_body_far_boxes_tick_ms": median_ms(boxes), "whole_body_obstacle_tick_ms": median_ms(near),
              "whole_body_obstacles_tick_ms": median_ms(spheres), "repulsor_ticks": crowded["repulsor_ticks"],
              "whole_body_ticks": ticks, "ticks": args.ticks, "rounds": args.rounds,
              "mink_version": metadata.version("mink")}
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
