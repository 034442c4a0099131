"""`aif bench`: many episodes of several agents, in parallel processes or on Ray, resumable.

jobs (the episodes of a run and their identity) -> a backend (local processes or Ray tasks) runs
each through tasks.episode_runner -> store (episodes.jsonl, appended and fsynced per episode)
-> summary (summary.json, summary.md) and plot (stages.png). The command is tasks.commands.bench.
"""
