"""Benchmark: the Fetch's control and RGB-D rates against bare MuJoCo, in one run.

Prints one JSON line:
  control_steps_per_s       30 Hz control steps (8 substeps, action applied, observe() read)
                            through FetchRobot, no rendering, robot in an empty walled room
  raw_control_steps_per_s   the same number of bare mj_step substeps on the same model, per
                            control step (8 substeps), measured in the same run
  rgbd_pairs_per_s          head-camera RGB-D pairs (128 x 128) through FetchRobot.rgbd
  raw_rgbd_pairs_per_s      bare mujoco.Renderer pairs (one RGB render + one depth render) of the
                            same camera and scene, shadows and reflections off as in the robot
plus the ratios. Each rate is the best of `--repeats` interleaved trials (the machine is shared).
Targets (issue 3): >= 2000 control steps/s and >= 0.67 of raw; >= 200 pairs/s and >= 0.75 of raw.

Run: python examples/benchmarks/robot_sim.py [--steps 3000] [--frames 300] [--repeats 5]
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

ROOM_HALF = 4.0          # m: a 8 m x 8 m room with 2.5 m walls
CAMERA = "head_camera"
SIZE = 128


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


def time_robot_steps(robot: FetchRobot, steps: int) -> float:
    """Control steps/s: drive in a 0.6 m circle with the arm swinging, reading observe() each step."""
    arm = np.array([0.3, -0.2, 0.4, 0.3, -0.4, 0.5, 0.6])
    actions = [make_action(0.3, 0.5, arm * (1 if (k // 30) % 2 else -1)) for k in range(60)]
    start = time.perf_counter()
    for k in range(steps):
        robot.step(actions[k % 60])
        robot.observe()
    return steps / (time.perf_counter() - start)


def time_raw_steps(model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> float:
    """Control steps/s of bare physics: mj_step with nstep=SUBSTEPS, nothing else."""
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data, nstep=SUBSTEPS)
    return steps / (time.perf_counter() - start)


def time_robot_rgbd(robot: FetchRobot, frames: int) -> float:
    robot.rgbd(CAMERA)                                   # opens the context (not timed)
    start = time.perf_counter()
    for _ in range(frames):
        robot.rgbd(CAMERA)
    return frames / (time.perf_counter() - start)


def time_raw_rgbd(renderer: mujoco.Renderer, data: mujoco.MjData, frames: int) -> float:
    """Bare mujoco.Renderer: an RGB render and a depth render of the same camera per pair."""
    start = time.perf_counter()
    for _ in range(frames):
        renderer.disable_depth_rendering()
        renderer.update_scene(data, camera=CAMERA)
        renderer.render()
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera=CAMERA)
        renderer.render()
    return frames / (time.perf_counter() - start)


def configure_raw_renderer(renderer: mujoco.Renderer) -> None:
    scene = renderer.scene
    scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="control steps per trial")
    parser.add_argument("--frames", type=int, default=300, help="RGB-D pairs per trial")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved trials; the best of each is kept")
    args = parser.parse_args(argv)

    model, data, robot = make_robot()
    raw_model, raw_data, _ = make_robot()             # same model, its own state
    control, raw_control = [], []
    for _ in range(args.repeats):
        control.append(time_robot_steps(robot, args.steps))
        raw_control.append(time_raw_steps(raw_model, raw_data, args.steps))

    pairs, raw_pairs = [], []
    with mujoco.Renderer(raw_model, SIZE, SIZE) as renderer:
        configure_raw_renderer(renderer)
        mujoco.mj_forward(raw_model, raw_data)
        time_raw_rgbd(renderer, raw_data, 5)             # warm-up
        for _ in range(args.repeats):
            pairs.append(time_robot_rgbd(robot, args.frames))
            raw_pairs.append(time_raw_rgbd(renderer, raw_data, args.frames))
    robot.close()

    result = {
        "control_steps_per_s": round(max(control), 1),
        "raw_control_steps_per_s": round(max(raw_control), 1),
        "rgbd_pairs_per_s": round(max(pairs), 1),
        "raw_rgbd_pairs_per_s": round(max(raw_pairs), 1),
    }
    result["control_ratio"] = round(result["control_steps_per_s"] / result["raw_control_steps_per_s"], 3)
    result["rgbd_ratio"] = round(result["rgbd_pairs_per_s"] / result["raw_rgbd_pairs_per_s"], 3)
    result["gl_backend"] = robots.gl.BACKEND
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
