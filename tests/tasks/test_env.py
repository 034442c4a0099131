"""The Gymnasium environments: registration, the checker, observations (DESIGN.md section 9),
seeding and episode choice, reward / termination / truncation, privileged access."""
import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tasks
from robots import gl
from robots.action import ActionError, make_action
from robots.fetch import ARM_REST
from tasks.env import PrepareGroceriesEnv, SetTableEnv, TidyHouseEnv
from tasks.episode_spec import EpisodeError
from tasks.episode_generation import make_episode, robot_start
from models.occupancy import OccupancyGrid

PROPRIOCEPTION = {"joint": (7,), "joint_vel": (7,), "wheel_pos": (2,), "base_pose": (3,), "ee_pos": (3,),
                  "is_holding": (1,), "obj_start": (3,), "obj_goal": (3,)}


def test_make_by_id_with_split_and_index():
    env = gym.make("aif/SetTable-v0", split="val", index=3)
    assert isinstance(env.unwrapped, SetTableEnv)
    assert env.unwrapped.episode == make_episode("SetTable", "val", 3)
    env.close()
    for task, env_id in tasks.ENV_IDS.items():
        assert gym.spec(env_id).entry_point == f"tasks.env:{task}Env"


@pytest.mark.parametrize("cls, split, index", [(TidyHouseEnv, "train", 4), (PrepareGroceriesEnv, "test", 1),
                                                (SetTableEnv, "val", 3)])
def test_passes_the_gymnasium_checker(cls, split, index):
    env = cls(split=split, index=index)
    check_env(env, skip_render_check=True)
    env.close()


def test_passes_the_gymnasium_checker_with_cameras():
    try:
        gl.require_rendering()
    except gl.RenderBackendError as error:
        pytest.skip(str(error))
    env = SetTableEnv(split="val", index=3, cameras=True)
    check_env(env, skip_render_check=True)
    env.close()


def test_observation_keys_shapes_and_targets():
    env = TidyHouseEnv(split="val", index=1)
    obs, info = env.reset(seed=3)
    assert {k: v.shape for k, v in obs.items()} == PROPRIOCEPTION
    assert env.observation_space.contains(obs)
    pick = env.episode.stages[0]
    np.testing.assert_allclose(obs["obj_start"], env.data.xipos[env.model.body(pick.object).id])
    np.testing.assert_allclose(obs["obj_goal"], pick.goal)
    assert info["stage"] == "pick_1" and info["stages_completed"] == 0 and not any(info["stages"].values())
    env.close()
    env = SetTableEnv(split="train", index=5)
    obs, _ = env.reset(seed=0)
    drawer = env.episode.stages[0].articulation
    np.testing.assert_allclose(obs["obj_start"], env.data.site_xpos[env.model.site(drawer.handle).id])
    np.testing.assert_allclose(obs["obj_goal"], env.world.handle_at(drawer.body, 0.45))
    env.close()


def test_camera_observations():
    try:
        gl.require_rendering()
    except gl.RenderBackendError as error:
        pytest.skip(str(error))
    env = SetTableEnv(split="val", index=0, cameras=True)
    obs, _ = env.reset(seed=0)
    for camera in ("head", "arm"):
        assert obs[f"{camera}_rgb"].shape == (128, 128, 3) and obs[f"{camera}_rgb"].dtype == np.uint8
        depth = obs[f"{camera}_depth"]
        assert depth.shape == (128, 128) and depth.dtype == np.float32 and 0.0 < depth.min() < 10.0
    assert obs["head_rgb"].std() > 5.0                       # a picture, not a blank frame
    assert env.observation_space.contains(obs)
    env.close()


def test_seed_picks_the_robot_start_and_repeats():
    env = SetTableEnv(split="train", index=2)
    obs, _ = env.reset(seed=11)
    x, y, yaw = robot_start(env.episode, 11)
    np.testing.assert_allclose(obs["base_pose"][:2], [x, y], atol=2e-3)
    assert abs(np.angle(np.exp(1j * (obs["base_pose"][2] - yaw)))) < 2e-3
    np.testing.assert_allclose(obs["joint"], ARM_REST, atol=2e-2)
    again, _ = env.reset(seed=11)
    for key in obs:
        np.testing.assert_array_equal(obs[key], again[key])
    other, _ = env.reset(seed=12)
    assert np.linalg.norm(other["base_pose"] - obs["base_pose"]) > 1e-3
    env.close()


def test_options_index_picks_another_episode():
    env = PrepareGroceriesEnv(split="val", index=0)
    env.reset(seed=0)
    first = env.model
    env.reset(seed=0, options={"index": 7})
    assert env.episode == make_episode("PrepareGroceries", "val", 7) and env.model is not first
    env.reset(seed=1)
    assert env.episode.index == 7                           # the choice sticks
    with pytest.raises(EpisodeError):
        env.reset(options={"index": -1})
    env.close()


def test_open_fridge_stays_open_in_prepare_groceries():
    env = PrepareGroceriesEnv(split="train", index=9)
    env.reset(seed=0)
    for _ in range(30):
        env.step(make_action())
    assert abs(env.world.joint("fridge_door_hinge") - 2.356) < 0.02
    env.close()


def test_pick_and_place_give_reward_and_stage_flags():
    env = TidyHouseEnv(split="train", index=3)
    env.reset(seed=0)
    pick = env.episode.stages[0]
    env.control.teleport_object(pick.object, env.robot.observe()["ee_pos"])
    obs, reward, terminated, truncated, info = env.step(make_action(gripper=1.0))
    assert reward == 1.0 and info["stages"]["pick_1"] and info["stage"] == "place_1" and info["held"] == pick.object
    assert obs["is_holding"][0] == 1.0 and not terminated and not truncated
    obs, reward, *_ = env.step(make_action())
    assert reward == 0.0
    env.step(make_action(gripper=-1.0))
    env.control.teleport_object(pick.object, pick.goal)
    obs, reward, terminated, _, info = env.step(make_action())
    assert reward == 1.0 and info["stages"]["place_1"] and info["progress"] == pytest.approx(0.2)
    assert obs["is_holding"][0] == 0.0 and not terminated
    env.close()


def test_truncates_at_max_steps():
    env = SetTableEnv(split="val", index=1)
    env.reset(seed=0)
    env.episode = dataclasses.replace(env.episode, max_steps=3)
    flags = [env.step(make_action())[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    env.close()


def test_bad_arguments_raise_domain_errors():
    with pytest.raises(EpisodeError):
        SetTableEnv(split="validation")
    env = SetTableEnv(split="val", index=0)
    with pytest.raises(EpisodeError):
        env.step(make_action())
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.zeros(9))
    env.close()


def test_privileged_information():
    env = SetTableEnv(split="train", index=8)
    env.reset(seed=0)
    info = env.privileged
    grid = info.floor_grid()
    assert isinstance(grid, OccupancyGrid) and grid.resolution == 0.05 and grid.occupied.any()
    assert info.traversable().shape == grid.shape
    start = grid.to_cell(env.robot.observe()["base_pose"][:2])
    assert info.traversable()[tuple(start)]
    states = info.joint_states()
    assert set(states) == {a.body for a in env.privileged.articulations} and all(s.is_closed for s in states.values())
    poses = info.object_poses()
    assert set(poses) == {o.name for o in env.episode.objects}
    np.testing.assert_array_equal(poses["obj_0"].pos, env.data.xipos[env.model.body("obj_0").id])
    # opening the drawer (a privileged teleport) moves its inside surface and the bowl in it
    drawer = env.episode.stages[0].articulation
    bowl = env.episode.targets[0].object
    before, bowl_before = info.receptacle_poses()[f"{drawer.body}_inside"].centre, poses[bowl].pos
    assert bowl in env.control.contents(drawer)
    env.control.set_articulation(drawer, 0.45)
    axis = env.data.xaxis[env.model.joint(drawer.joint).id]
    np.testing.assert_allclose(info.receptacle_poses()[f"{drawer.body}_inside"].centre - before, 0.45 * axis, atol=1e-9)
    np.testing.assert_allclose(info.object_poses()[bowl].pos - bowl_before, 0.45 * axis, atol=1e-9)
    assert info.joint_states()[drawer.body].is_open
    from tasks.teleport import TeleportError
    env.control.set_articulation(drawer, -1e-12)            # resting against the soft limit: restorable
    with pytest.raises(TeleportError):
        env.control.set_articulation(drawer, drawer.upper + 0.1)
    env.close()


def test_specs_carry_the_tasks_max_episode_steps():
    from gymnasium.wrappers import TimeLimit

    from tasks.definitions import TASKS

    for task, env_id in tasks.ENV_IDS.items():
        assert gym.spec(env_id).max_episode_steps == TASKS[task].max_steps == tasks.MAX_STEPS[task]
        env = gym.make(env_id, split="val", index=0)
        limits = [w for w in _wrappers(env) if isinstance(w, TimeLimit)]
        assert len(limits) == 1 and env.unwrapped.episode.max_steps == TASKS[task].max_steps
        env.close()


def _wrappers(env):
    while hasattr(env, "env"):
        yield env
        env = env.env


@pytest.mark.parametrize("text, task", [("SetTable", "SetTable"), ("set_table", "SetTable"),
                                        ("prepare_groceries", "PrepareGroceries"), ("tidyhouse", "TidyHouse"),
                                        ("set_tables", None), ("", None)])
def test_task_names_in_either_spelling(text, task):
    assert tasks.task_name(text) == task
