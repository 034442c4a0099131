"""What a run's rows say: stage-wise completion per task and agent with 95 % intervals, success
and its standard error over seeds, failures, and per-skill success and retries.

Rates are fractions in [0, 1]. The interval is Wilson's score interval over all episodes and seeds
of a (task, agent) cell (it stays inside [0, 1] at rates of 0 and 1). `success_se` is the standard
error of the per-seed success rates (sample standard deviation / sqrt(seeds)), None with one seed.
Cells are built from rows sorted by identity, so the summary does not depend on completion order.
"""
from __future__ import annotations

import math
from collections import Counter, defaultdict

Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = Z95) -> list[float]:
    """[low, high] of the Wilson score interval for successes out of n (n > 0)."""
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)          # exact at the ends (no rounding)
    return [low, 1.0 if successes == n else min(1.0, centre + half)]


def _seed_se(rows: list[dict]) -> float | None:
    by_seed = defaultdict(list)
    for row in rows:
        by_seed[row["seed"]].append(float(row["success"]))
    if len(by_seed) < 2:
        return None
    rates = [sum(v) / len(v) for v in by_seed.values()]
    mean = sum(rates) / len(rates)
    variance = sum((r - mean) ** 2 for r in rates) / (len(rates) - 1)
    return math.sqrt(variance / len(rates))


def _skills(rows: list[dict]) -> dict:
    records = defaultdict(list)
    for row in rows:
        for record in row.get("skills", []):
            records[record["skill"]].append(record)
    return {name: {"records": len(rs), "success": sum(bool(r["success"]) for r in rs) / len(rs),
                   "attempts": sum(int(r["attempts"]) for r in rs) / len(rs),
                   "retries": sum(max(0, int(r["attempts"]) - 1) for r in rs) / len(rs)}
            for name, rs in sorted(records.items())}


def _cell(rows: list[dict]) -> dict:
    n = len(rows)
    names: list[str] = []
    for row in rows:                                  # stage order as the episodes give it
        names += [name for name in row["stages"] if name not in names]
    done = {name: sum(bool(row["stages"].get(name, False)) for row in rows) for name in names}
    successes = sum(bool(row["success"]) for row in rows)
    failures = [row["failure"] for row in rows if row.get("failure")]
    return {"episodes": n, "success": successes / n, "success_ci": wilson(successes, n), "success_se": _seed_se(rows),
            "stages": {name: done[name] / n for name in names},
            "stages_ci": {name: wilson(done[name], n) for name in names},
            "steps": sum(row["steps"] for row in rows) / n,
            "failures": len(failures),
            "failure_kinds": dict(sorted(Counter(f.split(":")[0] for f in failures).items())),
            "skills": _skills(rows)}


def summarise(rows: list[dict], order_tasks, order_agents, wall_s: float, episodes_run: int) -> dict:
    """The run's summary (summary.json). wall_s and episodes_per_hour are this invocation's."""
    from tasks.bench.jobs import row_key

    cells = defaultdict(list)
    for row in sorted(rows, key=row_key):
        cells[(row["task"], row["agent"])].append(row)
    tasks_out = {}
    for task in order_tasks:
        agents = {agent: _cell(cells[(task, agent)]) for agent in order_agents if cells[(task, agent)]}
        if agents:
            tasks_out[task] = agents
    return {"episodes": len(rows), "episodes_run": episodes_run, "wall_s": wall_s,
            "episodes_per_hour": episodes_run / wall_s * 3600.0 if wall_s > 0 and episodes_run else None,
            "tasks": tasks_out}


TIMING_KEYS = ("wall_s", "episodes_per_hour", "episodes_run")


def compact(summary: dict) -> dict:
    """The `--json` line: episodes, wall_s, episodes_per_hour, tasks -> agent -> success, success_se, stages."""
    return {"episodes": summary["episodes"], "wall_s": summary["wall_s"],
            "episodes_per_hour": summary["episodes_per_hour"],
            "tasks": {task: {agent: {key: cell[key] for key in ("success", "success_se", "stages")}
                             for agent, cell in agents.items()} for task, agents in summary["tasks"].items()}}


def _rate(value: float, interval: list[float]) -> str:
    return f"{100 * value:.1f} [{100 * interval[0]:.0f}, {100 * interval[1]:.0f}]"


def markdown(summary: dict) -> str:
    """summary.md: one stage table per task (rows: agents), then per-skill success and retries."""
    lines = [f"# aif bench: {summary['episodes']} episodes", "",
             "Stage-wise completion in % with 95 % Wilson intervals over episodes and seeds; "
             "success_se: standard error over seeds.", ""]
    for task, agents in summary["tasks"].items():
        stages = list(next(iter(agents.values()))["stages"])
        lines += [f"## {task}", "", "| agent | n | " + " | ".join(stages) + " | success | success_se | failures |",
                  "|---" * (len(stages) + 5) + "|"]
        for agent, cell in agents.items():
            se = "-" if cell["success_se"] is None else f"{100 * cell['success_se']:.1f}"
            lines.append(f"| {agent} | {cell['episodes']} | "
                         + " | ".join(_rate(cell["stages"].get(s, 0.0), cell["stages_ci"].get(s, [0.0, 0.0])) for s in stages)
                         + f" | {_rate(cell['success'], cell['success_ci'])} | {se} | {cell['failures']} |")
        lines.append("")
        skill_rows = [(agent, name, s) for agent, cell in agents.items() for name, s in cell["skills"].items()]
        if skill_rows:
            lines += ["| agent | skill | records | success % | attempts | retries |", "|---|---|---|---|---|---|"]
            lines += [f"| {agent} | {name} | {s['records']} | {100 * s['success']:.1f} | {s['attempts']:.2f} | "
                      f"{s['retries']:.2f} |" for agent, name, s in skill_rows]
            lines.append("")
    if summary["episodes_per_hour"] is not None:
        lines.append(f"Wall time {summary['wall_s']:.1f} s for {summary['episodes_run']} episodes run now "
                     f"({summary['episodes_per_hour']:.0f} episodes per hour).")
    return "\n".join(lines) + "\n"
