"""The episodes of a benchmark run, their identity, and how one is executed in a worker.

A job is one episode of one agent: (task, split, index, seed, agent) plus the run's max steps, fault
options and map choice (`--map`, one per run: the run folder's options hold it, and every row
carries it as "map"). Its identity (`Job.key`) is what resume compares: (task, split, index, seed,
agent, grasp_failure, base_noise, sensor_noise).
"""
from __future__ import annotations

import traceback
from dataclasses import dataclass

from tasks.faults import Faults


@dataclass(frozen=True)
class Job:
    task: str
    split: str
    index: int
    seed: int
    agent: str
    max_steps: int | None
    faults: Faults
    map: str = "privileged"

    @property
    def key(self) -> tuple:
        return (self.task, self.split, self.index, self.seed, self.agent, *self.faults.as_dict().values())


def row_key(row: dict) -> tuple:
    """A row's identity, as Job.key."""
    return (row["task"], row["split"], int(row["index"]), int(row["seed"]), row["agent"],
            float(row["grasp_failure"]), float(row["base_noise"]), float(row["sensor_noise"]))


def make_jobs(tasks_: tuple[str, ...], split: str, episodes: int, seeds: int, agents: tuple[str, ...],
              max_steps: int | None, faults: Faults, map: str = "privileged") -> list[Job]:
    """Every episode of the run, seed-major and then index, task, agent: a run cut short is balanced."""
    return [Job(task, split, index, seed, agent, max_steps, faults, map)
            for seed in range(seeds) for index in range(episodes) for task in tasks_ for agent in agents]


def stage_names(task: str, split: str, index: int) -> list[str]:
    from tasks.episode_generation import make_episode

    return [stage.name for stage in make_episode(task, split, index).stages]


def failed_row(job: Job, reason: str, trace: str | None = None, wall_s: float = 0.0) -> dict:
    """The row of an episode that ended outside the runner (timeout, dead worker): nothing completed."""
    try:
        stages = {name: False for name in stage_names(job.task, job.split, job.index)}
    except Exception:                                   # an episode that cannot even be made
        stages = {}
    return {"task": job.task, "split": job.split, "index": job.index, "seed": job.seed, "agent": job.agent,
            "success": False, "stages": stages, "steps": 0, "wall_s": float(wall_s), "failure": reason,
            "traceback": trace, **job.faults.as_dict(), "skills": [], "map": job.map,
            "provenance": {"agent_config": None}}


def execute(job: Job) -> dict:
    """Run one job (in a worker): build the agent from its spec, run the episode, never raise."""
    from tasks.bench.agents import resolve
    from tasks.episode_runner import run_episode

    try:
        agent = resolve(job.agent, job.map)()
        config = agent.config() if hasattr(agent, "config") else None
    except Exception as error:
        return failed_row(job, f"agent could not be made: {type(error).__name__}: {error}", traceback.format_exc())
    row = run_episode(agent, job.task, job.split, job.index, job.seed, max_steps=job.max_steps, faults=job.faults)
    row["agent"], row["map"] = job.agent, job.map
    row["provenance"] = {"agent_config": config}
    return row
