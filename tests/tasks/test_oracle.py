"""The privileged scripted oracle completes fixed episodes of every task through env.step, and the
end state is checked directly in MuJoCo (not through the environment's own predicates)."""
import numpy as np
import pytest

from tasks.env import PrepareGroceriesEnv, SetTableEnv, TidyHouseEnv
from tasks.oracle import ScriptedOracle
from tasks.stages import Close, Open


@pytest.mark.parametrize("cls, split, index", [
    (TidyHouseEnv, "train", 12), (TidyHouseEnv, "val", 17), (PrepareGroceriesEnv, "train", 43),
    (PrepareGroceriesEnv, "test", 5), (SetTableEnv, "val", 3), (SetTableEnv, "test", 20),
])
def test_oracle_completes_the_episode(cls, split, index):
    env = cls(split=split, index=0)
    result = ScriptedOracle(env).run(seed=index, index=index)
    assert result.success and all(result.stages.values())
    assert list(result.stages) == [stage.name for stage in env.episode.stages]
    assert result.episode_return == len(env.episode.stages) and 0 < result.steps < env.episode.max_steps
    data, model = env.data, env.model
    for target in env.episode.targets:
        centre = data.xipos[model.body(target.object).id]
        assert np.linalg.norm(centre - np.array(target.goal)) <= 0.15
    assert env.robot.held is None
    for stage in env.episode.stages:
        if isinstance(stage, (Open, Close)):
            q = data.qpos[model.joint(stage.articulation.joint).qposadr[0]]
            assert q <= stage.articulation.closed_at           # SetTable ends with both closed
    if cls is PrepareGroceriesEnv:
        assert data.qpos[model.joint("fridge_door_hinge").qposadr[0]] > 2.0      # left open, as it started
    env.close()


def test_physical_oracle_pulls_drawer_and_fridge_handles(monkeypatch):
    """SetTable with the four articulation stages done by pulling handles (no joint teleports)."""
    from tasks.teleport import PrivilegedControl

    env = SetTableEnv(split="test", index=0)
    oracle = ScriptedOracle(env, physical=True)
    calls = []
    original = PrivilegedControl.set_articulation
    monkeypatch.setattr(PrivilegedControl, "set_articulation",
                        lambda self, art, q: calls.append(art.joint) or original(self, art, q))
    result = oracle.run(seed=2, index=6)
    assert calls == [] and oracle.script_errors == []
    assert result.success and all(result.stages.values()) and result.steps > 200    # pulling takes time
    env.close()


def test_oracle_reports_the_stage_that_did_not_register(monkeypatch):
    """A drawer that jams at 0.3 m (below the 0.4 m open threshold): the run stops, unsuccessful,
    with no stage flagged, instead of looping."""
    from tasks.teleport import PrivilegedControl

    original = PrivilegedControl.set_articulation
    monkeypatch.setattr(PrivilegedControl, "set_articulation", lambda self, art, q: original(self, art, min(q, 0.3)))
    env = SetTableEnv(split="train", index=0)
    result = ScriptedOracle(env).run(seed=0)
    assert not result.success and not any(result.stages.values()) and result.episode_return == 0.0
    # jammed at 0.3 m: physics leaves it within nanometres of it (either side, sleeping or not)
    assert 0.25 < env.world.joint(env.episode.stages[0].articulation.joint) <= 0.3 + 1e-6
    env.close()
