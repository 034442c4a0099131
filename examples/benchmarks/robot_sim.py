"""Benchmark: the Fetch's control and RGB-D rates against bare MuJoCo, in one run.

Prints one JSON line:
  control_steps_per_s       30 Hz control steps through FetchRobot (step(action) with its 8
                            substeps, then observe()), no rendering, robot in an empty walled room
  raw_control_steps_per_s   the same number of bare mj_step substeps on the same model doing the
                            same motion (the robot's ctrl replayed, mj_step(nstep=8) per control
                            step), measured in the same run
  rgbd_pairs_per_s          head-camera RGB-D pairs (128 x 128) through FetchRobot.rgbd
  raw_rgbd_pairs_per_s      bare mujoco.Renderer pairs (one RGB render + one depth render) of the
                            same camera and scene, shadows and reflections off as in the robot
plus the two ratios and the GL backend. The machine is shared, so the robot and the bare loop run
in alternating short chunks of `--chunk` steps (or frames), and each rate comes from the median
chunk: short chunks mostly run between the scheduler's preemptions, so load from other processes
inflates few of them. Targets (issue 3): >= 2000 control steps/s and >= 0.67 of raw; >= 200 pairs/s
and >= 0.75 of raw.

Run: python examples/benchmarks/robot_sim.py [--steps 1500] [--frames 300] [--repeats 5] [--chunk 5]
"""
from __future__ import annotations

import argparse
import json
import time

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from robots.action import make_action
from robots.fetch import ARM_REST, SUBSTEPS, add_fetch
from robots.robot import FetchRobot

ROOM_HALF = 4.0          # m: an 8 m x 8 m room with 2.5 m walls
CAMERA = "head_camera"
SIZE = 128
ARM_SWING = np.array([0.3, -0.2, 0.4, 0.3, -0.4, 0.5, 0.6])
#: one 2 s cycle of actions: drive in a 0.6 m circle, the arm swinging back and forth
ACTIONS = [make_action(0.3, 0.5, ARM_SWING * (1 if (k // 30) % 2 else -1)) for k in range(60)]


def empty_room() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "empty_room"
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[ROOM_HALF, ROOM_HALF, 0.1],
                            rgba=[0.6, 0.6, 0.55, 1])
    for k, (x, y, hx, hy) in enumerate([(ROOM_HALF, 0, 0.05, ROOM_HALF), (-ROOM_HALF, 0, 0.05, ROOM_HALF),
                                        (0, ROOM_HALF, ROOM_HALF, 0.05), (0, -ROOM_HALF, ROOM_HALF, 0.05)]):
        spec.worldbody.add_geom(name=f"wall_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, 1.25],
                                pos=[x, y, 1.25], rgba=[0.85, 0.8, 0.7, 1])
    spec.worldbody.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1], castshadow=False,
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    add_fetch(spec)
    return spec


def make_robot():
    model = empty_room().compile()
    data = mujoco.MjData(model)
    robot = FetchRobot(model, data)
    robot.set_arm(ARM_REST)
    return model, data, robot


def actuator_controls(robot: FetchRobot) -> list[np.ndarray]:
    """The data.ctrl vector the robot writes for each action of the cycle (for the bare loop)."""
    controls = []
    for action in ACTIONS:
        robot.step(action)
        controls.append(robot.data.ctrl.copy())
    return controls


def robot_steps(robot: FetchRobot, first: int, count: int) -> float:
    """Seconds for `count` control steps through the interface: step(action), then observe()."""
    start = time.perf_counter()
    for k in range(first, first + count):
        robot.step(ACTIONS[k % 60])
        robot.observe()
    return time.perf_counter() - start


def raw_steps(model: mujoco.MjModel, data: mujoco.MjData, controls, first: int, count: int) -> float:
    """Seconds for `count` control steps of bare physics: write ctrl, mj_step with nstep=SUBSTEPS."""
    start = time.perf_counter()
    for k in range(first, first + count):
        data.ctrl[:] = controls[k % 60]
        mujoco.mj_step(model, data, nstep=SUBSTEPS)
    return time.perf_counter() - start


def robot_pairs(robot: FetchRobot, count: int) -> float:
    start = time.perf_counter()
    for _ in range(count):
        robot.rgbd(CAMERA)
    return time.perf_counter() - start


def raw_pairs(renderer: mujoco.Renderer, data: mujoco.MjData, count: int) -> float:
    """Seconds for `count` bare mujoco.Renderer pairs: an RGB render and a depth render of the camera."""
    start = time.perf_counter()
    for _ in range(count):
        renderer.disable_depth_rendering()
        renderer.update_scene(data, camera=CAMERA)
        renderer.render()
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera=CAMERA)
        renderer.render()
    return time.perf_counter() - start


def chunked_rates(total: int, chunk: int, repeats: int, ours, theirs) -> tuple[float, float]:
    """Alternate chunks of `chunk` items: ours(first, n), then theirs(first, n) (each returns
    seconds), `repeats` times over `total` items; each rate is chunk / the median chunk time, which
    discounts chunks in which another process took the core."""
    seconds_ours, seconds_theirs = [], []
    for _ in range(repeats):
        for first in range(0, total - chunk + 1, chunk):
            seconds_ours.append(ours(first, chunk))
            seconds_theirs.append(theirs(first, chunk))
    return chunk / float(np.median(seconds_ours)), chunk / float(np.median(seconds_theirs))


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500, help="control steps per trial")
    parser.add_argument("--frames", type=int, default=300, help="RGB-D pairs per trial")
    parser.add_argument("--repeats", type=int, default=5, help="passes over --steps and --frames")
    parser.add_argument("--chunk", type=int, default=5, help="steps or pairs per alternating chunk")
    args = parser.parse_args(argv)

    _, _, robot = make_robot()
    raw_model, raw_data, raw_robot = make_robot()     # same model, its own state
    controls = actuator_controls(raw_robot)           # the robot's ctrl per action, replayed bare
    control, raw_control = chunked_rates(
        args.steps, args.chunk, args.repeats, lambda first, n: robot_steps(robot, first, n),
        lambda first, n: raw_steps(raw_model, raw_data, controls, first, n))

    with mujoco.Renderer(raw_model, SIZE, SIZE) as renderer:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        mujoco.mj_forward(raw_model, raw_data)
        robot_pairs(robot, 5)                             # open the robot's context (warm-up)
        raw_pairs(renderer, raw_data, 5)
        pairs, bare_pairs = chunked_rates(args.frames, args.chunk, args.repeats, lambda _, n: robot_pairs(robot, n),
                                       lambda _, n: raw_pairs(renderer, raw_data, n))
    robot.close()

    result = {
        "control_steps_per_s": round(control, 1),
        "raw_control_steps_per_s": round(raw_control, 1),
        "rgbd_pairs_per_s": round(pairs, 1),
        "raw_rgbd_pairs_per_s": round(bare_pairs, 1),
        "control_ratio": round(control / raw_control, 3),
        "rgbd_ratio": round(pairs / bare_pairs, 3),
        "gl_backend": robots.gl.BACKEND,
    }
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
