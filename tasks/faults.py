"""Injected faults, an environment option: `TaskEnv(..., faults=Faults(grasp_failure=0.3))`.

- grasp_failure P: each grasp attempt on a free object is refused with probability P (the magic
  grasp closes on nothing); a handle is never refused. An attempt is a run of control steps with a
  grasp command (> 0) and an object in reach; it ends when the command is <= 0 (robots.grasp).
- base_noise S: zero-mean Gaussian noise of standard deviation S added to the executed forward
  speed (m/s) and yaw rate (rad/s) of every control step (robots.robot), standing still included.
- sensor_noise S: zero-mean Gaussian noise of standard deviation S added to every proprioceptive
  observation entry (joint, joint_vel, wheel_pos, base_pose, ee_pos; SI units), independently per
  step; angles are wrapped back to (-pi, pi]. is_holding and the task targets are exact, and so is
  everything privileged (the oracle, the stage metrics see true state).

Each fault draws from its own stream of the episode seed and the episode's identity
(`Faults.seeded(seed, episode)`: numpy SeedSequence(seed, spawn_key=(stream, crc32("task/split/index")))
with stream 1 grasp, 2 base, 3 sensor), so the same seed gives the same faults, two episodes run
with one seed do not share their draws, and turning one fault on leaves the others' draws
unchanged. A fault of 0 installs no hook at all: the episode is bit-for-bit the fault-free one.
"""
from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

from fg_engine.angles import wrap


NOISY_KEYS = ("joint", "joint_vel", "wheel_pos", "base_pose", "ee_pos")
_STREAMS = {"grasp_failure": 1, "base_noise": 2, "sensor_noise": 3}     # SeedSequence spawn keys


class FaultError(ValueError):
    """A fault option outside its range."""


@dataclass(frozen=True)
class Faults:
    """grasp_failure: probability in [0, 1]; base_noise, sensor_noise: standard deviations >= 0."""

    grasp_failure: float = 0.0
    base_noise: float = 0.0
    sensor_noise: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise FaultError(f"{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if not 0.0 <= self.grasp_failure <= 1.0:
            raise FaultError(f"grasp_failure is a probability in [0, 1], got {self.grasp_failure}")
        for name in ("base_noise", "sensor_noise"):
            if getattr(self, name) < 0.0:
                raise FaultError(f"{name} is a standard deviation (>= 0), got {getattr(self, name)}")

    def as_dict(self) -> dict[str, float]:
        """The three options by name (the benchmark row's fault keys)."""
        return asdict(self)

    def seeded(self, seed: int, episode: tuple[str, str, int]) -> "SeededFaults":
        """The fault draws of `episode` (task, split, index) run from `seed`."""
        return SeededFaults(self, int(seed), episode)


def fault_stream(seed: int, episode: tuple[str, str, int], fault: str) -> np.random.Generator:
    """The generator of one fault (a key of _STREAMS) in one episode run from `seed`."""
    task, split, index = episode
    identity = zlib.crc32(f"{task}/{split}/{int(index)}".encode())
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(_STREAMS[fault], identity)))


class SeededFaults:
    """One episode's hooks; each is None when its fault is off (nothing is then drawn)."""

    def __init__(self, faults: Faults, seed: int, episode: tuple[str, str, int]) -> None:
        self.faults = faults
        self._grasp_rng = fault_stream(seed, episode, "grasp_failure")
        self._base_rng = fault_stream(seed, episode, "base_noise")
        self._sensor_rng = fault_stream(seed, episode, "sensor_noise")

    @property
    def grasp_refusal(self) -> Callable[[str], bool] | None:
        """refuse(object name) -> True when this attempt is refused (robots.grasp.MagicGrasp)."""
        if self.faults.grasp_failure == 0.0:
            return None
        p = self.faults.grasp_failure
        return lambda name: bool(self._grasp_rng.random() < p)

    @property
    def base_perturbation(self) -> Callable[[], np.ndarray] | None:
        """perturb() -> (2,) added to (forward speed, yaw rate) of one step (robots.robot.FetchRobot)."""
        if self.faults.base_noise == 0.0:
            return None
        sigma = self.faults.base_noise
        return lambda: self._base_rng.normal(0.0, sigma, size=2)

    def perturb_observation(self, obs: dict) -> dict:
        """`obs` with noise added in place to NOISY_KEYS (joint angles and yaw wrapped); returns it."""
        sigma = self.faults.sensor_noise
        if sigma == 0.0:
            return obs
        for key in NOISY_KEYS:
            obs[key] = obs[key] + self._sensor_rng.normal(0.0, sigma, size=obs[key].shape)
        obs["joint"] = wrap(obs["joint"])
        obs["base_pose"][2] = wrap(obs["base_pose"][2])
        return obs
