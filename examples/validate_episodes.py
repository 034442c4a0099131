"""Validate generated episodes: settling, goals on surfaces, collision-free paths (tasks.validation).

    python examples/validate_episodes.py --episodes 1000 [--tasks SetTable ...] [--seed 0] [--workers 2]

Per task the N episodes are spread over the splits as 60 % train, 20 % val, 20 % test (episode
indices 0, 1, ... of each split, so every layout of a split is used in turn). Prints one line per
invalid episode with its problems, then a JSON line per task and the total count of invalid ones.
"""
from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

SPLIT_SHARE = (("train", 0.6), ("val", 0.2), ("test", 0.2))


def episode_keys(task: str, count: int) -> list[tuple[str, str, int]]:
    """(task, split, index) of `count` episodes of `task`, spread over the splits."""
    sizes = [int(round(count * share)) for _, share in SPLIT_SHARE]
    sizes[0] += count - sum(sizes)
    return [(task, split, index) for (split, _), size in zip(SPLIT_SHARE, sizes) for index in range(size)]


def check(key_and_seed: tuple[tuple[str, str, int], int]) -> dict:
    from tasks.episode_generation import make_episode
    from tasks.validation import check_episode

    (task, split, index), seed = key_and_seed
    result = check_episode(make_episode(task, split, index), seed)
    return {"task": task, "split": split, "index": index, "valid": result.valid, "problems": list(result.problems),
            "displacement": result.max_displacement, "penetration": result.max_penetration, "cells": result.path_cells}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000, help="episodes per task")
    parser.add_argument("--tasks", nargs="*", default=["TidyHouse", "PrepareGroceries", "SetTable"])
    parser.add_argument("--seed", type=int, default=0, help="seed of every robot start")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    args = parser.parse_args(argv)
    total_invalid = 0
    for task in args.tasks:
        jobs = [(key, args.seed) for key in episode_keys(task, args.episodes)]
        start = time.perf_counter()
        if args.workers > 1:
            with ProcessPoolExecutor(args.workers) as pool:
                results = list(pool.map(check, jobs, chunksize=8))
        else:
            results = [check(job) for job in jobs]
        seconds = time.perf_counter() - start
        invalid = [r for r in results if not r["valid"]]
        for r in invalid:
            print(f"INVALID {r['task']} {r['split']} #{r['index']}: {'; '.join(r['problems'])}")
        total_invalid += len(invalid)
        print(json.dumps({"task": task, "episodes": len(results), "invalid": len(invalid), "seed": args.seed,
                          "max_displacement_m": max(r["displacement"] for r in results),
                          "max_penetration_m": max(r["penetration"] for r in results),
                          "mean_swept_cells": sum(r["cells"] for r in results) / len(results),
                          "seconds": round(seconds, 1), "episodes_per_s": round(len(results) / seconds, 2)}))
    print(f"invalid episodes: {total_invalid}")
    return 0 if total_invalid == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
