"""Benchmark: `env.step` control steps per second in the apartment scenes, sleeping off and on.

For each task, two environments of the same episode (split, index) are reset with the same seed:
one with MuJoCo's sleeping off (`mjENBL_SLEEP` cleared, the physics before issue 10) and one with
it on. Both then replay the same fixed action cycle: the base drives a 0.6 m circle (0.3 m/s,
0.5 rad/s) and reverses every 4 s, while the seven arm joints swing back and forth. Prints one
JSON line per task:

  steps_per_s_before / _after   env.step calls per second (step + stage tracking + observation),
                                sleeping off / on; from the median of alternating chunks
  speedup                       after / before
  contacts_before / _after      mean data.ncon after each control step
  awake_trees_after             mean data.ntree_awake (sleeping on) of the model's ntree
  base_divergence_m             largest distance between the two runs' base positions (the same
                                trajectory with and without sleeping)

The machine is shared, so time is this process's CPU time (time.process_time: what one core
spends on it, not the wall time other processes take), the two environments run in alternating
short chunks of `--chunk` steps, and each rate comes from the median chunk.
Target (issue 10): >= 2000 steps/s after, on one core.

Run: python examples/benchmarks/env_step.py [--tasks TidyHouse,PrepareGroceries,SetTable]
     [--split val] [--index 0] [--seed 0] [--steps 900] [--chunk 10]
"""
from __future__ import annotations

import argparse
import json
import time

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)
import mujoco
import numpy as np

from robots.action import make_action
from tasks.env import PrepareGroceriesEnv, SetTableEnv, TidyHouseEnv

ENVS = {"TidyHouse": TidyHouseEnv, "PrepareGroceries": PrepareGroceriesEnv, "SetTable": SetTableEnv}
SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
ARM_SWING = np.array([0.3, -0.2, 0.4, 0.3, -0.4, 0.5, 0.6])
CYCLE = 240                                   # control steps (8 s): drive one way 4 s, then back


def action(k: int) -> np.ndarray:
    """The k-th action of the fixed cycle: circle forward then backward, arm swinging every 1 s."""
    direction = 1.0 if (k % CYCLE) < CYCLE // 2 else -1.0
    swing = 1.0 if (k // 30) % 2 else -1.0
    return make_action(0.3 * direction, 0.5, ARM_SWING * swing)


class Run:
    """One environment of the episode with sleeping forced on or off, stepping the action cycle."""

    def __init__(self, task: str, split: str, index: int, seed: int, sleeping: bool) -> None:
        self.env = ENVS[task](split=split, index=index)
        self.env.reset(seed=seed)                              # compiles the scene
        flags = self.env.model.opt.enableflags
        self.env.model.opt.enableflags = (flags | SLEEP) if sleeping else (flags & ~SLEEP)
        self.env.reset(seed=seed)                              # same scene, reset under the flag
        self.k, self.contacts, self.awake, self.base = 0, [], [], []

    def steps(self, count: int) -> float:
        """CPU seconds for `count` env.step calls (bookkeeping outside the timed loop)."""
        env, data = self.env, self.env.data
        ncon, awake, base = [], [], []
        start = time.process_time()
        for k in range(self.k, self.k + count):
            obs, *_ = env.step(action(k))
            ncon.append(data.ncon)
            awake.append(data.ntree_awake)
            base.append(obs["base_pose"][:2])
        seconds = time.process_time() - start
        self.k += count
        self.contacts += ncon
        self.awake += awake
        self.base += base
        return seconds


def measure(task: str, split: str, index: int, seed: int, steps: int, chunk: int) -> dict:
    before, after = Run(task, split, index, seed, False), Run(task, split, index, seed, True)
    seconds_before, seconds_after = [], []
    for _ in range(steps // chunk):
        seconds_before.append(before.steps(chunk))
        seconds_after.append(after.steps(chunk))
    rate_before = chunk / float(np.median(seconds_before))
    rate_after = chunk / float(np.median(seconds_after))
    divergence = np.linalg.norm(np.array(before.base) - np.array(after.base), axis=1).max()
    result = {
        "task": task, "split": split, "index": index, "seed": seed, "steps": before.k,
        "steps_per_s_before": round(rate_before, 1),
        "steps_per_s_after": round(rate_after, 1),
        "speedup": round(rate_after / rate_before, 2),
        "contacts_before": round(float(np.mean(before.contacts)), 1),
        "contacts_after": round(float(np.mean(after.contacts)), 1),
        "awake_trees_after": round(float(np.mean(after.awake)), 1),
        "ntree": int(after.env.model.ntree),
        "base_divergence_m": round(float(divergence), 4),
    }
    before.env.close()
    after.env.close()
    return result


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(ENVS), help="comma list of " + ", ".join(ENVS))
    parser.add_argument("--split", default="val")
    parser.add_argument("--index", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=900, help="control steps per environment")
    parser.add_argument("--chunk", type=int, default=10, help="steps per alternating chunk")
    args = parser.parse_args(argv)
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    unknown = [t for t in tasks if t not in ENVS]
    if unknown or args.steps < args.chunk or args.chunk < 1:
        parser.error(f"unknown task(s) {unknown}" if unknown else "need --steps >= --chunk >= 1")
    results = []
    for task in tasks:
        result = measure(task, args.split, args.index, args.seed, args.steps, args.chunk)
        print(json.dumps(result), flush=True)
        results.append(result)
    return results


if __name__ == "__main__":
    main()
