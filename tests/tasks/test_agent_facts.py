"""The agent's privileged facts agree with the simulator: handles moved by MuJoCo's own kinematics,
stage and target bookkeeping from the episode."""
import robots  # noqa: F401

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import tasks  # noqa: F401
from models.agent.facts import JointKind, StageKind
from tasks.agent_facts import task_facts


@pytest.fixture(scope="module")
def set_table():
    env = gym.make("aif/SetTable-v0", split="val", index=3)
    _, info = env.reset(seed=0)
    yield env.unwrapped, info["facts"]
    env.close()


def test_reset_info_carries_the_facts(set_table):
    env, facts = set_table
    assert facts.task == "SetTable"
    assert [s.name for s in facts.stages] == [s.name for s in env.episode.stages]
    assert [s.kind for s in facts.stages][:4] == [StageKind.OPEN, StageKind.PICK, StageKind.PLACE, StageKind.CLOSE]
    bowl, apple = facts.targets
    assert bowl.start_inside.startswith("drawer_") and apple.start_inside == "fridge_door"
    assert bowl.goal_inside is None and apple.goal_inside is None
    np.testing.assert_allclose(bowl.goal, env.episode.targets[0].goal)
    assert facts.floor.occupied.any()
    assert len(facts.obstacle_centres) > 20


@pytest.mark.parametrize("name, q", [("fridge_door", 1.2), ("fridge_door", 2.3), ("drawer_0", 0.35)])
def test_handle_at_matches_mujoco_kinematics(set_table, name, q):
    env, facts = set_table
    art = facts.articulation(name)
    model, data = env.model, mujoco.MjData(env.model)
    data.qpos[:] = env.data.qpos
    data.qpos[model.joint(model.body_jntadr[model.body(name).id]).qposadr[0]] = q
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(art.handle_at(q), data.site_xpos[model.site(f"handle_{name}").id], atol=1e-9)
    if art.kind is JointKind.HINGE:             # the door's front normal turns with it (its frame's y)
        normal = data.xmat[model.body(name).id].reshape(3, 3)[:, 1].copy()
        normal[2] = 0.0
        np.testing.assert_allclose(art.front_at(q), normal / np.linalg.norm(normal), atol=1e-9)


def test_facts_of_an_open_fridge_start_open():
    env = gym.make("aif/PrepareGroceries-v0", split="val", index=3)
    _, info = env.reset(seed=0)
    door = info["facts"].articulation("fridge_door")
    assert door.q == pytest.approx(2.356, abs=1e-3) and door.q >= door.open_at
    assert task_facts(env).articulation("fridge_door").q == pytest.approx(door.q)
    env.close()
