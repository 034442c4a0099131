"""How much of the control loop the agent takes, per task, without cameras.

    python examples/benchmarks/agent_speed.py [--steps 600] [--split val] [--index 0] [--seed 0]

One JSON line per task: {"task", "agent_steps_per_s", "physics_steps_per_s", "agent_share", "steps",
"process_first_step_s"}: control steps per second of agent + physics (the episode loop as `aif
episode` runs it), of physics alone replaying the same actions on a fresh reset of the same episode
and seed, and the agent's fraction of the loop's time (agent.step time over agent.step + env.step
time, same run).

The process's first agent loads every compiled kernel from numba's on-disk cache when it is made,
reset and takes its first step (about half a second, once per process: a benchmark worker pays it
once for all its episodes). Timed inside the first task's loop it made that task's share depend on
the order of the tasks, so a throwaway agent is made, reset and takes one step on the episode first
(`process_first_step_s`, reported, not in the share); the measured agent's own first step (building
its fused plans) is in the loop. Both loops run inside
`tasks.steady_heap.frozen_heap()`, as `aif episode` and the benchmark runner run theirs.
"""
from __future__ import annotations

import argparse
import json
import time

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)

import gymnasium as gym
import numpy as np

import tasks  # noqa: F401
from tasks.steady_heap import frozen_heap

TASKS = ("TidyHouse", "PrepareGroceries", "SetTable")


def measure(task: str, agent_factory, steps: int, split: str, index: int, seed: int) -> dict:
    env = gym.make(f"aif/{task}-v0", split=split, index=index)
    obs, info = env.reset(seed=seed)
    start = time.perf_counter()
    warm = agent_factory()
    warm.reset(obs, info)
    warm.step(obs)
    first_step_s = time.perf_counter() - start
    obs, info = env.reset(seed=seed)
    agent = agent_factory()
    agent.reset(obs, info)
    actions, agent_s, physics_s = [], 0.0, 0.0
    with frozen_heap():
        for _ in range(steps):
            start = time.perf_counter()
            action = agent.step(obs)
            middle = time.perf_counter()
            obs, _, terminated, truncated, _ = env.step(action)
            agent_s += middle - start
            physics_s += time.perf_counter() - middle
            actions.append(np.array(action))
            if terminated or truncated:
                break
    env.reset(seed=seed)
    with frozen_heap():
        start = time.perf_counter()
        for action in actions:
            env.step(action)
        replay_s = time.perf_counter() - start
    env.close()
    return {"task": task, "agent_steps_per_s": round(len(actions) / (agent_s + physics_s), 1),
            "physics_steps_per_s": round(len(actions) / replay_s, 1),
            "agent_share": round(agent_s / (agent_s + physics_s), 3), "steps": len(actions),
            "process_first_step_s": round(first_step_s, 3)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--split", default="val")
    parser.add_argument("--index", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--agent", default="aif", help="aif, baseline or module:factory")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    args = parser.parse_args(argv)
    from tasks.bench.agents import resolve_agent

    factory = resolve_agent(args.agent)
    for task in args.tasks:
        print(json.dumps(measure(task, factory, args.steps, args.split, args.index, args.seed)), flush=True)


if __name__ == "__main__":
    main()
