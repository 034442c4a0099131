"""`aif bench`: a run killed with SIGKILL (runner and workers) resumes to exactly the rows and summary
of an uninterrupted run; 1 worker, 2 workers and Ray give identical episodes; an episode that raises,
hangs or kills its worker is a failed row with its reason while the others complete; a folder
written with other options is refused. Small runs of the oracle with --max-steps."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from tasks.bench.jobs import row_key
from tasks.bench.oracle_agent import OracleAgent
from tasks.bench.summary import TIMING_KEYS
from tasks.cli import main

HERE = Path(__file__).resolve().parent
AGENT = "test_bench:slow_oracle"
EPISODES, SEEDS = 1, 2
TOTAL = 3 * EPISODES * SEEDS                                      # tasks x episodes x seeds
RUN = ["--task", "all", "--split", "val", "--episodes", str(EPISODES), "--seeds", str(SEEDS), "--agent", AGENT,
       "--max-steps", "40",
       "--grasp-failure", "0.3", "--base-noise", "0.01", "--sensor-noise", "0.01"]
TIMING_ROW_KEYS = ("wall_s", "provenance")


# --- agents injected through module:factory (workers import this module by name) ----------------
class SlowOracle(OracleAgent):
    """The oracle, 20 ms per step: a run lasts long enough to be killed in the middle."""

    name = "slow_oracle"

    def step(self, obs):
        time.sleep(0.02)
        return super().step(obs)


def slow_oracle():
    return SlowOracle()


class Injected(OracleAgent):
    """The oracle, except at its third step of episode 1 (raises), 2 (hangs) and 3 (kills its process)."""

    def reset(self, obs, info):
        self.index, self.count = info["episode"][2], 0
        super().reset(obs, info)

    def step(self, obs):
        self.count += 1
        if self.count == 3 and self.index == 1:
            raise RuntimeError("injected failure at step 3")
        if self.count == 3 and self.index == 2:
            time.sleep(3600)
        if self.count == 3 and self.index == 3:
            os._exit(3)
        return super().step(obs)


def injected():
    return Injected()


# --- helpers ---------------------------------------------------------------------------------------
def bench(out: Path, *options: str, workers: int = 1, backend: str = "local") -> int:
    return main(["bench", *RUN, "--out", str(out), "--workers", str(workers), "--backend", backend, *options])


def rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]


def results(out: Path) -> dict:
    """key -> row without its timing and provenance, each key checked to appear once."""
    found = rows(out)
    counts = Counter(row_key(row) for row in found)
    assert max(counts.values()) == 1, [key for key, n in counts.items() if n > 1]
    return {row_key(row): {k: v for k, v in row.items() if k not in TIMING_ROW_KEYS} for row in found}


def summary(out: Path) -> dict:
    data = json.loads((out / "summary.json").read_text())
    return {k: v for k, v in data.items() if k not in TIMING_KEYS + ("provenance",)}


def live_in_group(group: int) -> list[int]:
    """Processes of process group `group` that are not zombies (read from /proc)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == group and fields[0] not in "ZX":
                alive.append(int(entry.name))
    return alive


@pytest.fixture(scope="module")
def reference(tmp_path_factory, monkeypatch_module):
    out = tmp_path_factory.mktemp("bench") / "one_worker"
    assert bench(out, workers=1) == 0
    return out


@pytest.fixture(scope="module")
def monkeypatch_module():
    patch = pytest.MonkeyPatch()
    patch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
    patch.syspath_prepend(str(HERE))
    yield patch
    patch.undo()


# --- tests -----------------------------------------------------------------------------------------
def test_reference_run_rows_and_summary(reference):
    found = results(reference)
    assert len(found) == TOTAL
    for row in rows(reference):
        assert row["failure"] is None and row["agent"] == AGENT and row["grasp_failure"] == 0.3
        assert set(row["provenance"]) >= {"commit", "dirty", "packages", "python", "agent_config"}
        assert row["provenance"]["agent_config"] == {"agent": "oracle", "physical": False}
        assert [r["skill"] for r in row["skills"]][:2] in (["Pick", "Place"], ["Open", "Pick"], ["Pick"], ["Open"])
    data = json.loads((reference / "summary.json").read_text())
    for task, agents in data["tasks"].items():
        cell = agents[AGENT]
        task_rows = [r for r in rows(reference) if r["task"] == task]
        assert cell["success"] == pytest.approx(sum(r["success"] for r in task_rows) / (EPISODES * SEEDS))
        by_seed = [sum(r["success"] for r in task_rows if r["seed"] == s) / EPISODES for s in (0, 1)]
        se = abs(by_seed[0] - by_seed[1]) / 2                     # sample std of 2 values / sqrt(2)
        assert cell["success_se"] == pytest.approx(se)
        first = next(iter(cell["stages"]))
        assert cell["stages"][first] == sum(r["stages"][first] for r in task_rows) / (EPISODES * SEEDS)
    assert (reference / "stages.png").stat().st_size > 10_000 and "## SetTable" in (reference / "summary.md").read_text()


def test_ray_gives_the_episodes_of_one_local_worker(reference, tmp_path):
    """(Two local workers against one: the killed-and-resumed run below has two.)"""
    pytest.importorskip("ray")
    assert bench(tmp_path / "ray", workers=2, backend="ray") == 0
    assert results(tmp_path / "ray") == results(reference)


def test_sigkill_mid_run_then_resume_equals_the_uninterrupted_run(reference, tmp_path):
    """Two workers, killed, resumed: the rows and summary of the one-worker reference run."""
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "tasks.cli", "bench", *RUN, "--out", str(out), "--workers", "2", "--json"]
    runner = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    episodes = out / "episodes.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not episodes.exists() or len(episodes.read_bytes().splitlines()) < 2):
        time.sleep(0.05)
    os.killpg(runner.pid, signal.SIGKILL)                        # the runner and its workers
    runner.wait()
    time.sleep(0.5)
    assert live_in_group(runner.pid) == []
    written = len(episodes.read_bytes().splitlines())
    assert 2 <= written < TOTAL                                  # killed in the middle
    with open(episodes, "ab") as handle:                         # and as if in the middle of a write
        handle.write(b'{"task": "TidyHouse", "spl')
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.splitlines()[-1])["episodes"] == TOTAL
    assert results(out) == results(reference)                    # every episode exactly once
    assert summary(out) == summary(reference)


def test_an_episode_that_raises_hangs_or_dies_is_a_failed_row(tmp_path, monkeypatch_module):
    out = tmp_path / "faulty"
    code = main(["bench", "--task", "TidyHouse", "--split", "val", "--episodes", "5", "--agent", "test_bench:injected",
                 "--max-steps", "40", "--workers", "2", "--episode-timeout", "4", "--out", str(out), "--json"])
    assert code == 0
    by_index = {row["index"]: row for row in rows(out)}
    assert sorted(by_index) == [0, 1, 2, 3, 4]
    assert by_index[1]["failure"] == "RuntimeError: injected failure at step 3"
    assert "injected failure" in by_index[1]["traceback"] and by_index[1]["steps"] == 2
    assert by_index[2]["failure"].startswith("timeout: the episode ran past 4 s")
    assert by_index[3]["failure"] == "worker died (exit code 3)"
    for index in (1, 2, 3):
        assert not by_index[index]["success"] and list(by_index[index]["stages"])[:2] == ["pick_1", "place_1"]
    for index in (0, 4):
        assert by_index[index]["failure"] is None and by_index[index]["success"]
    cell = json.loads((out / "summary.json").read_text())["tasks"]["TidyHouse"]["test_bench:injected"]
    assert cell["failures"] == 3 and cell["success"] == pytest.approx(2 / 5)
    assert cell["failure_kinds"] == {"RuntimeError": 1, "timeout": 1, "worker died (exit code 3)": 1}


def test_a_folder_of_another_run_is_refused(reference, capsys):
    capsys.readouterr()
    code = main(["bench", *RUN[:5], "3", *RUN[6:], "--out", str(reference)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"aif bench: error: {reference} holds a run with other options (episodes: 1 there, 3 now); "
                   "use another --out, or the same options to resume it"]
