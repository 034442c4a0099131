"""Physically opening and closing a drawer and the fridge door: the Fetch grasps the handle with the
magic grasp and moves its gripper along a scripted path (tasks.handle_script); the drawer or
door moves only because the weld drags it, and the predicates follow MuJoCo's joint position."""
import numpy as np
import pytest

from tasks import predicates
from tasks.env import SetTableEnv
from tasks.handle_script import HandleScript
from tasks.stages import Close, Open


def _scripted(index: int, stage: int):
    env = SetTableEnv(split="train", index=index)
    env.reset(seed=index)
    art = env.episode.stages[stage].articulation
    script = HandleScript(env, art)
    script.stand()
    return env, art, script


@pytest.mark.parametrize("index, stage, q_open, rate", [(0, 0, 0.47, 0.15), (22, 0, 0.47, 0.15),
                                                         (0, 4, 1.55, 0.4), (43, 4, 1.55, 0.4)])
def test_fetch_opens_and_closes_by_the_handle(index, stage, q_open, rate):
    env, art, script = _scripted(index, stage)
    open_stage, close_stage = Open("open", art), Close("close", art)
    assert predicates.is_closed(script.q, art) and not open_stage.done(env.world)
    script.grasp()
    assert env.robot.held == art.body
    ee_before = env.robot.observe()["ee_pos"]
    seen = script.move_joint(q_open, rate)
    q_mujoco = float(env.data.qpos[env.model.joint(art.joint).qposadr[0]])
    assert seen[-1] == q_mujoco
    assert predicates.is_open(q_mujoco, art) and open_stage.done(env.world) and not close_stage.done(env.world)
    assert env.robot.held == art.body                                   # held all the way
    # the hand really travelled with the handle (the weld keeps them together)
    handle = env.data.site_xpos[env.model.site(art.handle).id]
    assert np.linalg.norm(env.robot.observe()["ee_pos"] - ee_before) > 0.3
    assert np.linalg.norm(env.robot.observe()["ee_pos"] - handle) < 0.05
    assert not env.control.robot_collisions()
    script.move_joint(0.0, rate)
    assert predicates.is_closed(script.q, art) and close_stage.done(env.world) and not open_stage.done(env.world)
    script.release()
    assert env.robot.held is None
    env.close()


def test_released_drawer_stays_where_it_was_pulled():
    env, art, script = _scripted(3, 0)
    script.grasp()
    script.move_joint(0.3, 0.15)                       # between the closed and open thresholds
    script.release()
    for _ in range(30):
        env.robot.step(np.zeros(10))
    q = script.q
    assert 0.25 < q < 0.35 and not predicates.is_open(q, art) and not predicates.is_closed(q, art)
    env.close()
