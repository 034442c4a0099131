"""Injected faults (tasks.faults): each does what it says, the draws come from the episode seed's
documented streams, a fault of 0 changes nothing, and the same seed gives the same faults."""
import zlib

import numpy as np
import pytest

from robots.action import make_action
from tasks.env import SetTableEnv, TidyHouseEnv
from tasks.faults import NOISY_KEYS, FaultError, Faults
from tasks.handle_script import HandleScript


def stream(seed, key, episode=("TidyHouse", "train", 3)):
    """The documented stream of a fault: SeedSequence(seed, spawn_key=(key, crc32("task/split/index")))."""
    identity = zlib.crc32("/".join(map(str, episode)).encode())
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key, identity)))


@pytest.mark.parametrize("options", [dict(grasp_failure=1.5), dict(grasp_failure=-0.1), dict(base_noise=-1.0),
                                     dict(sensor_noise=float("nan")), dict(base_noise=True), dict(sensor_noise="1")])
def test_out_of_range_options_are_refused(options):
    with pytest.raises(FaultError):
        Faults(**options)


def test_options_are_floats_by_name():
    assert Faults(grasp_failure=1, base_noise=0.1).as_dict() == {"grasp_failure": 1.0, "base_noise": 0.1,
                                                                   "sensor_noise": 0.0}


def attempts(env, n):
    """n grasp attempts on the first pick's object, teleported into the hand each time: (held?) per attempt."""
    obj = env.episode.stages[0].object
    held = []
    for _ in range(n):
        env.control.teleport_object(obj, env.robot.observe()["ee_pos"])
        env.step(make_action(gripper=1.0))
        env.step(make_action(gripper=1.0))            # the same attempt: the draw stands
        held.append(env.robot.held == obj)
        env.step(make_action(gripper=-1.0))           # open: the attempt ends
    return np.array(held)


@pytest.mark.parametrize("p", [0.0, 0.4, 1.0])
def test_grasp_refusal_per_attempt_follows_its_stream(p):
    env = TidyHouseEnv(split="train", index=3, faults=Faults(grasp_failure=p))
    env.reset(seed=5)
    held = attempts(env, 60)
    expected = np.ones(60, bool) if p == 0.0 else stream(5, 1).random(60) >= p
    np.testing.assert_array_equal(held, expected)
    if p == 0.4:
        assert 0.2 < 1.0 - held.mean() < 0.6          # refused about 40 % of the time
    env.close()


def test_a_handle_is_never_refused():
    env = SetTableEnv(split="val", index=3, faults=Faults(grasp_failure=1.0))
    env.reset(seed=0)
    drawer = env.episode.stages[0].articulation
    script = HandleScript(env, drawer, step=env.step)
    script.stand()
    script.grasp()                                     # raises unless the drawer's link is held
    assert env.robot.held == drawer.body
    env.close()


def test_base_noise_is_added_to_the_executed_speeds():
    sigma = 0.05
    env = TidyHouseEnv(split="train", index=3, faults=Faults(base_noise=sigma))
    env.reset(seed=2)
    forward = env.model.actuator("base_forward").id
    draws = stream(2, 2)
    start = env.robot.observe()["base_pose"].copy()
    for _ in range(200):
        action = make_action(forward=0.2, turn=-0.1)
        env.step(action)
        expected = action[:2] + draws.normal(0.0, sigma, size=2)
        np.testing.assert_allclose([env.data.ctrl[forward], env.data.ctrl[env.model.actuator("base_yaw").id]],
                                   expected, rtol=0, atol=1e-12)
    env.close()
    quiet = TidyHouseEnv(split="train", index=3)
    quiet.reset(seed=2)
    assert np.array_equal(quiet.robot.observe()["base_pose"], start)      # reset is fault-free
    for _ in range(200):
        quiet.step(make_action(forward=0.2, turn=-0.1))
    assert quiet.data.ctrl[forward] == 0.2
    quiet.close()


def test_sensor_noise_statistics_and_the_true_state_untouched():
    sigma = 0.02
    noisy = TidyHouseEnv(split="train", index=3, faults=Faults(sensor_noise=sigma))
    clean = TidyHouseEnv(split="train", index=3)
    obs_noisy, _ = noisy.reset(seed=4)
    obs_clean, _ = clean.reset(seed=4)
    errors = []
    for step in range(150):
        action = make_action(forward=0.1, arm=np.full(7, 0.05 * np.sin(step / 10)))
        obs_noisy, *_ = noisy.step(action)
        obs_clean, *_ = clean.step(action)
        for key in NOISY_KEYS:
            diff = obs_noisy[key] - obs_clean[key]
            if key in ("joint", "base_pose"):
                diff = np.angle(np.exp(1j * diff))     # angles compared on the circle
            errors.append(diff)
        for key in ("is_holding", "obj_start", "obj_goal"):
            np.testing.assert_array_equal(obs_noisy[key], obs_clean[key])
        assert noisy.observation_space.contains(obs_noisy)
    errors = np.concatenate(errors)                    # 150 steps x 22 entries
    assert abs(errors.mean()) < 3 * sigma / np.sqrt(errors.size)
    assert errors.std() == pytest.approx(sigma, rel=0.05)
    np.testing.assert_array_equal(noisy.data.qpos, clean.data.qpos)        # physics never sees the noise
    noisy.close()
    clean.close()


def run(seed, faults, steps=60):
    env = TidyHouseEnv(split="train", index=3, faults=faults)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    obj = env.episode.stages[0].object
    for step in range(steps):
        if step % 10 == 0:
            env.control.teleport_object(obj, env.robot.observe()["ee_pos"])
        obs, *_ = env.step(make_action(forward=0.1, turn=0.2, gripper=1.0 if step % 10 < 5 else -1.0))
        trace.append(obs)
    env.close()
    return trace


def test_same_seed_same_faults_other_seed_other_faults():
    faults = Faults(grasp_failure=0.5, base_noise=0.05, sensor_noise=0.01)
    first, again, other = run(7, faults), run(7, faults), run(8, faults)
    for a, b in zip(first, again):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    assert any(not np.array_equal(a["ee_pos"], b["ee_pos"]) for a, b in zip(first, other))


def test_zero_faults_install_no_hook():
    env = TidyHouseEnv(split="train", index=3, faults=Faults(0.0, 0.0, 0.0))
    env.reset(seed=3)
    assert env.robot.perturb_base is None and env.robot._grasp._refuse is None
    obs = {key: np.ones(3) for key in NOISY_KEYS}
    assert env._faults.perturb_observation(obs) is obs and all(np.array_equal(v, np.ones(3)) for v in obs.values())
    env.close()


def test_two_episodes_run_with_one_seed_draw_differently():
    faults = Faults(grasp_failure=0.5)
    refusals = []
    for index in (3, 4):
        env = TidyHouseEnv(split="train", index=index, faults=faults)
        env.reset(seed=1)
        refusals.append(~attempts(env, 40))
        np.testing.assert_array_equal(refusals[-1], stream(1, 1, ("TidyHouse", "train", index)).random(40) < 0.5)
        env.close()
    assert not np.array_equal(*refusals)
