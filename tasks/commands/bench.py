"""`aif bench --task T|all --split S --episodes N --seeds K --agent LIST [--map privileged|vbgs|vbgs-nav] --out DIR`:
benchmark episodes.

Episodes 0..N-1 of each task, seeds 0..K-1, for each agent of LIST (names of tasks.bench.agents
or `module:factory`), in `--workers` processes (or as Ray tasks with `--backend ray`). Each
finished episode is appended to DIR/episodes.jsonl at once; running the same command again
resumes (finished episodes are skipped); a DIR written with other options (the map choice among
them) is refused. At the end:
DIR/summary.json, DIR/summary.md and DIR/stages.png; `--json` prints the summary as the last
line of standard output.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from tasks.commands import arguments as types


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", metavar="T", type=types.task_or_all, default="all",
                        help="TidyHouse, PrepareGroceries, SetTable (or tidy_house, ...) or all (default)")
    parser.add_argument("--split", metavar="S", type=types.split, default="val", help="train, val (default) or test")
    parser.add_argument("--episodes", metavar="N", type=types.positive_int, default=100,
                        help="episode indices 0..N-1 (100)")
    parser.add_argument("--seeds", metavar="K", type=types.positive_int, default=1, help="seeds 0..K-1 per episode (1)")
    parser.add_argument("--agent", metavar="LIST", default="aif,baseline",
                        help="comma list of aif, aif-noretry, aif-noreplan, baseline, oracle, or module:factory "
                             "(default aif,baseline)")
    types.add_map_argument(parser)
    parser.add_argument("--workers", metavar="W", type=types.positive_int, default=os.cpu_count() or 1,
                        help="worker processes or Ray tasks in flight (default: all cores)")
    parser.add_argument("--out", metavar="DIR", type=Path, required=True,
                        help="output folder (created; re-run to resume)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON, the last line of stdout")
    parser.add_argument("--max-steps", metavar="N", type=types.positive_int, default=None,
                        help="control steps per episode at most (default: the task's)")
    parser.add_argument("--episode-timeout", metavar="S", type=types.positive_seconds, default=900.0,
                        help="seconds an episode may run before it is recorded as failed (900)")
    parser.add_argument("--backend", choices=("local", "ray"), default="local", help="local processes or Ray tasks")
    parser.add_argument("--address", metavar="ADDR", default=None, help="a Ray cluster's address (with --backend ray)")
    types.add_fault_arguments(parser)


def _backend(args):
    if args.address and args.backend != "ray":
        raise types.CommandError("--address needs --backend ray")
    if args.backend == "local":
        from tasks.bench.local_pool import LocalBackend

        return LocalBackend(args.workers, args.episode_timeout)
    try:
        import ray  # noqa: F401
    except ModuleNotFoundError:
        from tasks.bench.agents import EXTRAS

        raise types.CommandError(f"--backend ray needs ray; install it with {EXTRAS['ray']}") from None
    from tasks.bench.ray_backend import RayBackend

    return RayBackend(args.workers, args.episode_timeout, args.address)


class _Progress:
    """tqdm bar: episodes done (resumed ones included), success so far, ETA."""

    def __init__(self, total: int, done: list[dict]) -> None:
        from tqdm import tqdm

        self.successes, self.finished = sum(bool(r["success"]) for r in done), len(done)
        self.bar = tqdm(total=total, initial=len(done), unit="ep", desc="aif bench", file=sys.stderr,
                        dynamic_ncols=True, mininterval=0.5)
        self._postfix()

    def _postfix(self) -> None:
        if self.finished:
            self.bar.set_postfix_str(f"success {100.0 * self.successes / self.finished:.1f}%", refresh=False)

    def update(self, row: dict) -> None:
        self.successes += bool(row["success"])
        self.finished += 1
        self._postfix()
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def run(args: argparse.Namespace) -> int:
    from tasks.bench.agents import parse_agents
    from tasks.bench.jobs import make_jobs
    from tasks.bench.plot import plot_stages
    from tasks.bench.provenance import provenance
    from tasks.bench.store import RunStore
    from tasks.bench.summary import compact, markdown, summarise
    from tasks.faults import Faults

    agents = parse_agents(args.agent, args.map)
    faults = Faults(args.grasp_failure, args.base_noise, args.sensor_noise)
    backend = _backend(args)
    options = {"tasks": list(args.task), "split": args.split, "episodes": args.episodes, "seeds": args.seeds,
               "agents": list(agents), "max_steps": args.max_steps, "episode_timeout": args.episode_timeout,
               "faults": faults.as_dict(), "map": args.map}
    store = RunStore(args.out, options)
    jobs = make_jobs(args.task, args.split, args.episodes, args.seeds, agents, args.max_steps, faults, args.map)
    wanted = {job.key for job in jobs}
    todo = [job for job in jobs if job.key not in store.rows]
    origin = provenance()
    progress = _Progress(len(jobs), [row for key, row in store.rows.items() if key in wanted])

    def on_row(row: dict) -> None:
        row["provenance"] = {**origin, **row.get("provenance", {})}
        store.append(row)
        progress.update(row)

    start = time.perf_counter()
    try:
        backend.run(todo, on_row)
    except KeyboardInterrupt:
        progress.close()
        print(f"aif bench: interrupted; {len(store.rows)} episodes are saved in {store.path}, "
              "run the same command again to resume", file=sys.stderr)
        return 130
    finally:
        progress.close()
        store.close()
    wall_s = time.perf_counter() - start
    rows = [row for key, row in store.rows.items() if key in wanted]
    summary = summarise(rows, args.task, agents, wall_s, len(todo))
    store.write_json("summary.json", {**summary, "options": options, "provenance": origin})
    (store.folder / "summary.md").write_text(markdown(summary))
    plot_stages(summary, store.folder / "stages.png")
    if args.json:
        print(json.dumps(compact(summary)))
    else:
        print(markdown(summary), end="")
        print(f"wrote {store.folder}/episodes.jsonl, summary.json, summary.md, stages.png")
    return 0
