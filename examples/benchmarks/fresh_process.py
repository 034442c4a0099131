"""A snippet timed in fresh processes sharing one new numba cache folder: first emptied, then warm.

`first_runs(code)` runs `code` (which prints a JSON line with "wall" and "cpu" seconds last, and
optionally "part": the seconds of the part being measured, without the process's imports) twice
with NUMBA_CACHE_DIR pointed at a new temporary folder: the first run compiles every kernel it
uses (a fresh machine), the second loads them from that cache (every later process).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile


def first_runs(code: str) -> list[dict]:
    """[{"numba_cache": "emptied" | "warm", "wall_s", "cpu_s"(, "part_s")}] for the two runs of `code`."""
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for state in ("emptied", "warm"):
            done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            times = json.loads(done.stdout.strip().splitlines()[-1])
            rows.append(dict(numba_cache=state, wall_s=round(times["wall"], 3), cpu_s=round(times["cpu"], 3)))
            if "part" in times:
                rows[-1]["part_s"] = round(times["part"], 3)
    return rows
