"""Run the privileged scripted oracle (tasks.oracle) on N episodes per task and print one JSON line
per task and split: full-task success rate, stage-wise success (a stage counts only when every
earlier stage succeeded), mean steps.

    python examples/oracle.py --episodes 100 [--split val] [--tasks SetTable] [--physical]

--physical opens and closes drawers and the fridge door by pulling the handle through the magic
grasp (tasks.handle_script) instead of setting the joint.
"""
from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

import tasks
from tasks.metrics import stage_success_rates
from tasks.oracle import ScriptedOracle


def run_task(task: str, split: str, episodes: int, seed: int, physical: bool) -> dict:
    env = gym.make(tasks.ENV_IDS[task], split=split, index=0).unwrapped
    oracle = ScriptedOracle(env, physical=physical)
    flags, successes, steps, failures = [], [], [], []
    started = time.perf_counter()
    for index in range(episodes):
        result = oracle.run(seed=seed + index, index=index)
        flags.append(list(result.stages.values()))
        successes.append(result.success)
        steps.append(result.steps)
        if not result.success:
            failures.append(index)
    env.close()
    names = list(result.stages)
    rates = stage_success_rates(flags)
    return {"task": task, "split": split, "physical_articulation": physical, "episodes": episodes, "success_rate": float(np.mean(successes)),
            "stage_success": dict(zip(names, map(float, rates))), "mean_steps": float(np.mean(steps)),
            "failed_indices": failures, "script_errors": oracle.script_errors[:5], "seconds": round(time.perf_counter() - started, 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--split", choices=["train", "val", "test", "all"], default="all")
    parser.add_argument("--tasks", nargs="+", choices=sorted(tasks.ENV_IDS), default=list(tasks.ENV_IDS))
    parser.add_argument("--seed", type=int, default=0, help="episode k runs with seed + k")
    parser.add_argument("--physical", action="store_true", help="pull handles instead of setting joints")
    args = parser.parse_args(argv)
    splits = ["train", "val", "test"] if args.split == "all" else [args.split]
    for task in args.tasks:
        for split in splits:
            print(json.dumps(run_task(task, split, args.episodes, args.seed, args.physical)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
