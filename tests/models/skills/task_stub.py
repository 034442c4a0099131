"""A stand-in task level for the skill-level tests: one state factor, the controls move_to_pick_0
and `second` (pick_0), and (given `reports`) the skill level's reports observed on port `task.report`."""
import numpy as np

from fg_engine import Model
from fg_engine.variables import Control


def declare_task_stub(m: Model, reports: list[str] | None = None, second: str = "pick_0") -> Control:
    with m.level("task", clock="event"):
        s = m.categorical("task.s", 2)
        u = m.control("task.skill", ["move_to_pick_0", second])
        m.transition(s, given=(s,), by=u, table=np.stack([np.eye(2)] * 2, axis=-1))
        if reports is not None:
            heard = m.categorical("task.heard", len(reports))
            m.likelihood("task.report", of=heard, table=np.eye(len(reports)), outcomes=reports)
    return u
