"""The scripted oracle as an agent of the benchmark runner: `--agent oracle`.

The oracle (tasks.oracle) is a script that calls `step(action)` deep inside its stages, while the
runner owns the loop and calls `agent.step(obs)`. `ScriptCoroutine` turns one into the other: the
script runs in a thread that hands each action to `resume()` and waits for that step's result, so
the two alternate strictly (one runs at any time; results are deterministic). The oracle is
privileged: the runner gives it the environment through `attach(env)` before `reset`.
"""
from __future__ import annotations

import queue
import threading

import numpy as np

from robots.action import make_action
from tasks.oracle import ScriptedOracle

_STOP = object()


class _Stopped(Exception):
    """Raised inside the script when the runner is done with it."""


class ScriptCoroutine:
    """body(step) runs in a thread; each step(action) suspends it until resume() brings the result."""

    def __init__(self, body) -> None:
        self._results: queue.Queue = queue.Queue(maxsize=1)
        self._actions: queue.Queue = queue.Queue(maxsize=1)
        self._thread = threading.Thread(target=self._main, args=(body,), daemon=True)
        self._started = self._finished = False

    def _main(self, body) -> None:
        try:
            if self._results.get() is _STOP:
                return
            body(self._step)
            self._actions.put(("done", None))
        except _Stopped:
            pass
        except BaseException as error:            # handed to the caller of resume()
            self._actions.put(("error", error))

    def _step(self, action):
        self._actions.put(("action", np.array(action, dtype=float)))
        result = self._results.get()
        if result is _STOP:
            raise _Stopped
        return result

    def resume(self, result) -> np.ndarray | None:
        """Send the last step's result (None the first time); the next action, None once the script ended."""
        if self._finished:
            return None
        if not self._started:
            self._thread.start()
            self._started = True
        self._results.put(result)
        kind, value = self._actions.get()
        if kind == "error":
            self._finished = True
            raise value
        if kind == "done":
            self._finished = True
            return None
        return value

    def stop(self) -> None:
        """End a script that is waiting for a result (no-op when it is not running)."""
        if self._started and not self._finished:
            self._finished = True
            self._results.put(_STOP)
            self._thread.join(timeout=5.0)


class OracleAgent:
    """The privileged oracle behind the agent protocol; after its script ends it stands still."""

    name = "oracle"

    def __init__(self, physical: bool = False) -> None:
        self.physical = bool(physical)
        self._env = None
        self._script: ScriptCoroutine | None = None
        self._oracle: ScriptedOracle | None = None

    def attach(self, env) -> None:
        """The (unwrapped) TaskEnv the runner steps: the oracle's privileged access."""
        self._env = env

    def reset(self, obs: dict, info: dict) -> None:
        if self._env is None:
            raise RuntimeError("the oracle is privileged: call attach(env) before reset (run_episode does)")
        self.close()
        self._oracle = ScriptedOracle(self._env, self.physical, step=lambda action: self._script_step(action))
        self._completed = self._env.tracker.completed
        self._script = ScriptCoroutine(lambda step: self._oracle.solve(info))
        self._first = True

    def _script_step(self, action):
        """What ScriptedOracle calls to step: hand the action to the runner, get its result back."""
        return self._script._step(action)

    def step(self, obs: dict) -> np.ndarray:
        result = None if self._first else self._result(obs)
        self._first = False
        action = self._script.resume(result)
        return make_action() if action is None else action

    def _result(self, obs):
        """The step result the script expects, read from the env the runner just stepped."""
        env, info = self._env, self._env.last_info
        reward = float(info["stages_completed"] - self._completed)
        self._completed = info["stages_completed"]
        terminated = bool(info["success"])
        truncated = not terminated and env.steps >= env.episode.max_steps
        return obs, reward, terminated, truncated, info

    def _finish(self) -> None:
        """Hand the script the result of the runner's last step, so the stage it was in is recorded
        (when that step ended the episode the script returns; otherwise it is stopped)."""
        if self._script is not None and not self._first:
            self._script.resume(self._result(None))
            self._script.stop()
            self._script = None

    def skill_records(self) -> list[dict]:
        self._finish()
        return [] if self._oracle is None else list(self._oracle.records)

    def config(self) -> dict:
        return {"agent": "oracle", "physical": self.physical}

    def close(self) -> None:
        self._finish()
        if self._script is not None:
            self._script.stop()
            self._script = None


def make_oracle(physical: bool = False) -> OracleAgent:
    return OracleAgent(physical=physical)
