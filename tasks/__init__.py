"""tasks: apartments, episodes, the three HAB tasks, stage metrics and Gymnasium environments.

Importing the package registers `aif/TidyHouse-v0`, `aif/PrepareGroceries-v0` and `aif/SetTable-v0`
by entry-point string, so nothing heavy (MuJoCo, the scene builders) is imported here. The specs
carry each task's `max_episode_steps` (MAX_STEPS, the same as tasks.definitions; a test checks it).
"""
from __future__ import annotations

import re

ENV_IDS = {
    "TidyHouse": "aif/TidyHouse-v0",
    "PrepareGroceries": "aif/PrepareGroceries-v0",
    "SetTable": "aif/SetTable-v0",
}
MAX_STEPS = {"TidyHouse": 5000, "PrepareGroceries": 4000, "SetTable": 4500}


def task_name(text: str) -> str | None:
    """The task's name for `text` given as SetTable, set_table, settable or set-table; None if none."""
    key = re.sub(r"[_\-\s]", "", str(text)).lower()
    return next((task for task in ENV_IDS if task.lower() == key), None)


def _register() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:          # gymnasium is a dependency; without it the package still imports
        return
    for task, env_id in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=f"tasks.env:{task}Env", max_episode_steps=MAX_STEPS[task])


_register()
