"""One benchmark episode: `run_episode(agent, task, split, index, seed)` -> the row of DESIGN.md
section 9.

The episode runs through the Gymnasium environment's `step`, so the benchmark's own stage metrics
judge it. The row: task, split, index, seed, agent, success, stages (name -> bool, in order),
steps, wall_s, failure (None when the episode ran to its end, successful or not; else the reason:
an exception of the agent or the environment, or a simulator blow-up), traceback (None or the
text), the fault options grasp_failure, base_noise, sensor_noise, and skills (the agent's
skill_records(), [] when it has none). Exceptions never escape: they become the row's failure.
"""
from __future__ import annotations

import time
import traceback as tb

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)

import gymnasium as gym
import mujoco
import numpy as np

import tasks
from tasks.faults import Faults
from tasks.steady_heap import frozen_heap

ROW_KEYS = ("task", "split", "index", "seed", "agent", "success", "stages", "steps", "wall_s", "failure",
            "traceback", "grasp_failure", "base_noise", "sensor_noise", "skills")


class SimulatorError(RuntimeError):
    """MuJoCo's state blew up (non-finite state or a bad-acceleration warning)."""


def _check_simulator(env, steps: int, bad_acc_before: int) -> None:
    data = env.data
    if data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > bad_acc_before:
        raise SimulatorError(f"simulator blow-up at step {steps}: MuJoCo reported a bad acceleration "
                             "(unstable or NaN) and reset its state")
    if not (np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()):
        raise SimulatorError(f"simulator blow-up at step {steps}: non-finite positions or velocities")


def agent_name(agent) -> str:
    """The agent's `name` attribute, else its class name (the bench puts its spec here instead)."""
    return str(getattr(agent, "name", None) or type(agent).__name__)


def run_episode(agent, task: str, split: str, index: int, seed: int, *, max_steps: int | None = None,
                faults: Faults = Faults(), observer=None) -> dict:
    """Run `agent` on episode (task, split, index) from `seed`; at most `max_steps` control steps
    (default: the task's). observer(env, obs, action, agent) is called after every step. An agent
with `env_options()` gets the environment made with those options (e.g. cameras on)."""
    start = time.perf_counter()
    row = {"task": task, "split": split, "index": int(index), "seed": int(seed), "agent": agent_name(agent),
           "success": False, "stages": {}, "steps": 0, "wall_s": 0.0, "failure": None, "traceback": None,
           **faults.as_dict(), "skills": []}
    env = None
    try:
        if task not in tasks.ENV_IDS:
            raise ValueError(f"unknown task {task!r} (one of {', '.join(tasks.ENV_IDS)})")
        env = gym.make(tasks.ENV_IDS[task], split=split, index=int(index), faults=faults, **_env_options(agent))
        obs, info = env.reset(seed=int(seed))
        base = env.unwrapped
        row["stages"] = dict(info["stages"])
        limit = base.episode.max_steps if max_steps is None else int(max_steps)
        if hasattr(agent, "attach"):
            agent.attach(base)
        agent.reset(obs, info)
        bad_acc = base.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        with frozen_heap():            # the set-up's objects out of the collector's passes
            while row["steps"] < limit:
                action = agent.step(obs)
                obs, _, terminated, truncated, info = env.step(action)
                row["steps"] += 1
                row["stages"], row["success"] = dict(info["stages"]), bool(info["success"])
                _check_simulator(base, row["steps"], bad_acc)
                if observer is not None:
                    observer(env, obs, action, agent)
                if terminated or truncated:
                    break
    except Exception as error:                  # the episode fails, the caller's run goes on
        row["success"] = False
        row["failure"] = f"{type(error).__name__}: {error}"
        row["traceback"] = tb.format_exc()
    finally:
        row["skills"] = _skill_records(agent)
        if hasattr(agent, "close"):
            try:
                agent.close()
            except Exception:                   # a failing close must not hide the episode's result
                pass
        if env is not None:
            env.close()
    row["wall_s"] = time.perf_counter() - start
    return row


def _env_options(agent) -> dict:
    """The environment options an agent asks for (`env_options()`, e.g. a map's cameras), else none."""
    return dict(agent.env_options()) if hasattr(agent, "env_options") else {}


def _skill_records(agent) -> list[dict]:
    if not hasattr(agent, "skill_records"):
        return []
    try:
        return [{"skill": str(r["skill"]), "attempts": int(r["attempts"]), "success": bool(r["success"]),
                 "steps": int(r["steps"])} for r in agent.skill_records()]
    except Exception as error:
        return [{"skill": "?", "attempts": 0, "success": False, "steps": 0, "error": f"{type(error).__name__}: {error}"}]
