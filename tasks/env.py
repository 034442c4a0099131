"""Gymnasium environments of the three tasks: `TaskEnv` and one subclass per task.

    env = gymnasium.make("aif/SetTable-v0", split="val", index=3)       # after `import tasks`
    obs, info = env.reset(seed=0)                 # the seed picks the robot's start pose
    obs, reward, terminated, truncated, info = env.step(action)          # action: (10,)

Observation (DESIGN.md section 9, world frame): joint (7, wrapped to (-pi, pi]), joint_vel (7),
wheel_pos (2, right, left), base_pose (3: x, y, yaw), ee_pos (3), is_holding (1), obj_start (3),
obj_goal (3) of the current stage (Pick / Place: the object's centre now and its goal; Open /
Close: the handle now and where it is when open / closed); with cameras=True also, per camera
(head, arm), rgb, depth, intrinsics, pose and self mask, and camera_fresh, rendered every
`camera_every` steps only (tasks.camera_observation; stale copies in between).
Reward: the number of stages completed on this step (the return is the stage progress).
terminated: task success (every stage in order, goals still holding, tasks.metrics);
truncated: the task's max steps reached. Privileged access: `env.unwrapped.privileged` (read)
and `env.unwrapped.control` (teleports); `env.unwrapped.last_info` is the info of the last reset or
step. faults=tasks.faults.Faults(...) injects grasp refusals, base and sensor noise, drawn from the
reset's seed (they act from the first step on; the settling after a reset is fault-free).
"""
from __future__ import annotations

import robots  # noqa: F401  (chooses the GL backend before mujoco is imported)

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from robots.action import ACTION_HIGH, ACTION_LOW, make_action
from robots.fetch import ARM_REST
from robots.robot import FetchRobot
from tasks.agent_facts import task_facts
from tasks.camera_observation import CameraObserver, camera_spaces
from tasks.teleport import PrivilegedControl
from tasks.episode_spec import Episode, EpisodeError
from tasks.episode_generation import make_episode, robot_start
from tasks.faults import Faults
from tasks.metrics import StageTracker
from tasks.privileged import PrivilegedInfo
from tasks.scene import compile_with_fetch, graspable_names, initial_state
from tasks.world import SimWorld

SETTLE_STEPS = 15            # control steps (0.5 s) of stillness after a reset, objects settle
IMAGE_SIZE = 128
MAX_DEPTH = 10.0
CAMERAS = ("head", "arm")          # as tasks.camera_observation.CAMERAS
_PROPRIOCEPTION = ("joint", "joint_vel", "wheel_pos", "base_pose", "ee_pos", "is_holding")


def _box(shape, low=-np.inf, high=np.inf) -> spaces.Box:
    return spaces.Box(low=low, high=high, shape=shape, dtype=np.float64)


def observation_space(cameras: bool) -> spaces.Dict:
    """The Dict space of the observation (see the module docstring)."""
    parts = {
        "joint": _box((7,), -np.pi, np.pi), "joint_vel": _box((7,)), "wheel_pos": _box((2,)),
        "base_pose": spaces.Box(np.array([-np.inf, -np.inf, -np.pi]), np.array([np.inf, np.inf, np.pi]),
                                dtype=np.float64),
        "ee_pos": _box((3,)), "is_holding": _box((1,), 0.0, 1.0), "obj_start": _box((3,)), "obj_goal": _box((3,)),
    }
    if cameras:
        parts.update(camera_spaces(IMAGE_SIZE, MAX_DEPTH))
    return spaces.Dict(parts)


class TaskEnv(gym.Env):
    """One task's episodes of `split`; `index` picks the episode (reset's options={"index": i} too);
    with `cameras`, the cameras render every `camera_every` steps (tasks.camera_observation)."""

    task: str = ""
    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(self, split: str = "train", index: int = 0, cameras: bool = False, faults: Faults = Faults(),
                 camera_every: int = 1) -> None:
        if not self.task:
            raise EpisodeError("TaskEnv is abstract: use TidyHouseEnv, PrepareGroceriesEnv or SetTableEnv")
        if not isinstance(faults, Faults):
            raise EpisodeError(f"faults must be a tasks.faults.Faults, got {type(faults).__name__}")
        self.split, self.cameras, self.faults = split, bool(cameras), faults
        if int(camera_every) != camera_every or camera_every < 1:
            raise EpisodeError(f"camera_every must be a positive integer, got {camera_every!r}")
        self.camera_every = int(camera_every)
        self.action_space = spaces.Box(ACTION_LOW.copy(), ACTION_HIGH.copy(), dtype=np.float64)
        self.observation_space = observation_space(self.cameras)
        self.episode: Episode = make_episode(self.task, split, index)      # validates split and index
        self.model: mujoco.MjModel | None = None
        self.robot: FetchRobot | None = None

    # --- building ------------------------------------------------------------------------------
    def _compile(self) -> None:
        self.model, self.data, self._handles = compile_with_fetch(self.episode)
        self._built_for = self.episode
        self._graspable = set(graspable_names(self.episode))

    def _fresh_robot(self, refuse_grasp=None) -> FetchRobot:
        if self.robot is not None:
            self.robot.close()
        return FetchRobot(self.model, self.data, graspable=graspable_names(self.episode), handles=self._handles,
                          image_size=IMAGE_SIZE, refuse_grasp=refuse_grasp)

    # --- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options and "index" in options:
            self.episode = make_episode(self.task, self.split, options["index"])
        if self.model is None or self._built_for != self.episode:
            self._compile()
        initial_state(self.model, self.data, self.episode)
        start_seed = seed if seed is not None else int(self.np_random.integers(2 ** 32))
        self._faults = self.faults.seeded(start_seed, (self.episode.task, self.episode.split, self.episode.index))
        self.robot = self._fresh_robot(self._faults.grasp_refusal)
        self.camera = CameraObserver(self.robot, self.model, self.data, self.camera_every, IMAGE_SIZE, MAX_DEPTH,
                                     self._held_object) if self.cameras else None
        self.start_pose = robot_start(self.episode, start_seed)
        self.robot.set_base_pose(*self.start_pose)
        self.robot.set_arm(ARM_REST)
        rest = make_action()
        for _ in range(SETTLE_STEPS):
            self.robot.step(rest)
        self.robot.perturb_base = self._faults.base_perturbation
        self.world = SimWorld(self.model, self.data, lambda: self.robot.held)
        self.privileged = PrivilegedInfo(self.model, self.data, self.episode)
        self.control = PrivilegedControl(self.model, self.data, self.robot, graspable_names(self.episode))
        self.tracker = StageTracker(self.episode.stages)
        self.steps = 0
        self._last_target = self.tracker.current.target(self.world)
        info = self._info(False)
        info["facts"] = task_facts(self)      # the privileged facts an agent may use (tasks.agent_facts)
        self.last_info = info
        return self._observe(), info

    def step(self, action):
        if self.robot is None:
            raise EpisodeError("call reset() before step()")
        self.robot.step(action)
        self.steps += 1
        reward = float(self.tracker.update(self.world))
        terminated = self.tracker.task_success(self.world)
        truncated = not terminated and self.steps >= self.episode.max_steps
        self.last_info = self._info(terminated)
        return self._observe(), reward, terminated, truncated, self.last_info

    def close(self) -> None:
        if self.robot is not None:
            self.robot.close()
            self.robot = None

    # --- observation and info ------------------------------------------------------------------
    @property
    def current_stage(self):
        """The first stage not yet completed (None once all are)."""
        return self.tracker.current

    def _observe(self) -> dict:
        raw = self.robot.observe()
        obs = {key: np.array(raw[key], dtype=np.float64) for key in _PROPRIOCEPTION}
        if self.tracker.current is not None:
            self._last_target = self.tracker.current.target(self.world)
        obs["obj_start"], obs["obj_goal"] = (np.array(v, dtype=np.float64) for v in self._last_target)
        if self.camera is not None:
            obs.update(self.camera.entries(self.steps))
        return self._faults.perturb_observation(obs)

    def _held_object(self) -> int | None:
        """The body id of the held free object (None when the hand is empty or holds a handle)."""
        held = self.robot.held
        return self.model.body(held).id if held is not None and held in self._graspable else None

    def _info(self, success: bool) -> dict:
        current = self.tracker.current
        return {
            "stages": self.tracker.flags(),
            "stages_completed": self.tracker.completed,
            "stage": None if current is None else current.name,
            "progress": self.tracker.completed / len(self.tracker.stages),
            "success": bool(success),
            "held": self.robot.held,
            "steps": self.steps,
            "episode": (self.episode.task, self.episode.split, self.episode.index),
        }


class TidyHouseEnv(TaskEnv):
    """TidyHouse: 5 objects between open surfaces; 10 stages; 5000 steps."""

    task = "TidyHouse"


class PrepareGroceriesEnv(TaskEnv):
    """PrepareGroceries: fridge open; 2 objects fridge -> counter, 1 counter -> fridge; 4000 steps."""

    task = "PrepareGroceries"


class SetTableEnv(TaskEnv):
    """SetTable: bowl from a drawer, apple from the fridge, to a table, closing both; 4500 steps."""

    task = "SetTable"
