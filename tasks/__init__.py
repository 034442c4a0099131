"""tasks: apartments, episodes, the three HAB tasks, stage metrics and Gymnasium environments.

Importing the package registers `aif/TidyHouse-v0`, `aif/PrepareGroceries-v0` and `aif/SetTable-v0`
by entry-point string, so nothing heavy (MuJoCo, the scene builders) is imported here.
"""
from __future__ import annotations

ENV_IDS = {
    "TidyHouse": "aif/TidyHouse-v0",
    "PrepareGroceries": "aif/PrepareGroceries-v0",
    "SetTable": "aif/SetTable-v0",
}


def _register() -> None:
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:          # gymnasium is a dependency; without it the package still imports
        return
    for task, env_id in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=f"tasks.env:{task}Env")


_register()
