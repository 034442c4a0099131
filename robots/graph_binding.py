"""The robot in the graph: sensor readings to observation ports, action variables to the 10-D action.

One control tick (DESIGN.md section 2): read the sensors -> `graph.observe(port, value)` for every
bound reading -> the scheduler runs every level that is due -> read the action variables ->
apply the 10-D action. `ObservationBinding` and `ActionReader` need no simulator (an agent fed
Gymnasium observation dicts uses them as they are); `RobotInGraph` closes the loop on a FetchRobot
and adds camera ports, which render only when bound.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from fg_engine import Categorical, Control, Event, Gaussian, Graph, Scheduler
from robots.action import ACTION_DIM, ARM_SLICE, GRIPPER_INDEX, clip_action
from robots.fetch_urdf import WHEEL_RADIUS, WHEEL_SEPARATION

GRIPPER_STATES = {"release": -1.0, "keep": 0.0, "grasp": 1.0}
BASE_FORMS = ("unicycle", "wheels")
CAMERA_KINDS = ("point_cloud", "rgbd")


class BindingError(ValueError):
    """A port, observation key or action variable that the graph or the robot does not have."""


def holding_index(value) -> int:
    """`is_holding` (1,) as an outcome index (0 empty, 1 holding) for a categorical port."""
    return int(np.asarray(value).reshape(-1)[0] > 0.5)


@dataclass(frozen=True)
class SensorPort:
    """Observation-dict entry `key` fed to graph port `port`, through `convert` when given."""

    key: str
    port: str
    convert: Callable[[Any], Any] | None = None


@dataclass(frozen=True)
class CameraPort:
    """Camera `camera` rendered each tick and fed to `port`: kind "point_cloud" gives (n, 6) world
    xyz + rgb in [0, 1]; kind "rgbd" gives the pair (rgb uint8 (s, s, 3), depth float32 (s, s) m)."""

    camera: str
    port: str
    kind: str = "point_cloud"

    def __post_init__(self) -> None:
        if self.kind not in CAMERA_KINDS:
            raise BindingError(f"camera port {self.port!r}: kind must be one of {CAMERA_KINDS}, got {self.kind!r}")


def _check_port(graph: Graph, port: str, what: str) -> None:
    if port not in graph.ports():
        raise BindingError(f"{what} is bound to port {port!r}, which graph {graph.name!r} does not have; "
                           f"its ports are {sorted(graph.ports())}")


class ObservationBinding:
    """Feeds an observation dict to the graph's ports.

    sensors: SensorPorts, or a mapping {observation key: port} (values fed unconverted).
    """

    def __init__(self, graph: Graph, sensors: Sequence[SensorPort] | Mapping[str, str]):
        if isinstance(sensors, Mapping):
            sensors = [SensorPort(key, port) for key, port in sensors.items()]
        self.graph = graph
        self.sensors: tuple[SensorPort, ...] = tuple(sensors)
        for sensor in self.sensors:
            _check_port(graph, sensor.port, f"observation {sensor.key!r}")

    def feed(self, observation: Mapping[str, Any]) -> None:
        """graph.observe(port, value) for every bound entry of `observation`."""
        for sensor in self.sensors:
            if sensor.key not in observation:
                raise BindingError(f"observation {sensor.key!r} (bound to port {sensor.port!r}) is missing; "
                                   f"the observation has {sorted(observation)}")
            value = observation[sensor.key]
            self.graph.observe(sensor.port, value if sensor.convert is None else sensor.convert(value))


@dataclass(frozen=True)
class ActionVariables:
    """Which graph variables make up the 10-D action (None: that part of the action is zero).

    arm: Gaussian, dim 7, joint velocity commands (rad/s). base: Gaussian, dim 2, either
    (V m/s, omega rad/s) (base_form "unicycle") or wheel angular velocities (dphi_R/dt, dphi_L/dt)
    in rad/s (base_form "wheels"), converted by V = r (w_R + w_L) / 2, omega = r (w_R - w_L) / l.
    gripper: Gaussian, dim 1 (its value is the command), or a Categorical/Control whose states are
    among "release", "keep", "grasp" (a Control's taken `value`, else its most probable state).
    The value row (row 0) of a Gaussian's mean is read.
    """

    arm: str | None = None
    base: str | None = None
    base_form: str = "unicycle"
    gripper: str | None = None

    def __post_init__(self) -> None:
        if self.base_form not in BASE_FORMS:
            raise BindingError(f"base_form must be one of {BASE_FORMS}, got {self.base_form!r}")


class ActionReader:
    """Reads the action variables of a graph into the (10,) action [V, omega, 7 arm, gripper]."""

    def __init__(self, graph: Graph, variables: ActionVariables,
                 radius: float = WHEEL_RADIUS, separation: float = WHEEL_SEPARATION):
        self.graph, self.variables = graph, variables
        self._radius, self._separation = float(radius), float(separation)
        self._arm = self._gaussian(variables.arm, 7, "arm")
        self._base = self._gaussian(variables.base, 2, "base")
        self._gripper_commands = np.zeros(0)          # per categorical state: its gripper command
        self._gripper = self._gripper_variable(variables.gripper)

    def _lookup(self, name: str, role: str):
        if name not in self.graph.variables:
            raise BindingError(f"{role} action variable {name!r} is not declared in graph {self.graph.name!r}")
        return self.graph.variables[name]

    def _gaussian(self, name: str | None, dim: int, role: str) -> Gaussian | None:
        if name is None:
            return None
        variable = self._lookup(name, role)
        if not isinstance(variable, Gaussian):
            raise BindingError(f"{role} action variable {name!r} must be a Gaussian, got {type(variable).__name__}")
        if variable.dim != dim:
            raise BindingError(f"{role} action variable {name!r} must have dim {dim}, got {variable.dim}")
        return variable

    def _gripper_variable(self, name: str | None):
        if name is None:
            return None
        variable = self._lookup(name, "gripper")
        if isinstance(variable, Gaussian):
            if variable.dim != 1:
                raise BindingError(f"gripper action variable {name!r} must have dim 1, got {variable.dim}")
            return variable
        if isinstance(variable, Categorical):
            unknown = [s for s in variable.states if s not in GRIPPER_STATES]
            if unknown:
                raise BindingError(f"gripper action variable {name!r} has states {unknown} outside "
                                   f"{tuple(GRIPPER_STATES)}")
            self._gripper_commands = np.array([GRIPPER_STATES[s] for s in variable.states])
            return variable
        raise BindingError(f"gripper action variable {name!r} must be a Gaussian or a Categorical, "
                           f"got {type(variable).__name__}")

    def _gripper_command(self) -> float:
        variable = self._gripper
        if variable is None:
            return 0.0
        if isinstance(variable, Gaussian):
            return float(variable.value[0])
        if isinstance(variable, Control) and variable.value is not None:
            return float(self._gripper_commands[variable.value])
        return float(self._gripper_commands[int(np.argmax(variable.probs))])

    def read(self) -> np.ndarray:
        """The (10,) action in physical units, unclipped (FetchRobot.step clips to the bounds)."""
        action = np.zeros(ACTION_DIM)
        if self._base is not None:
            first, second = self._base.value
            if self.variables.base_form == "wheels":
                first, second = (self._radius * (first + second) / 2.0,
                                 self._radius * (first - second) / self._separation)
            action[0], action[1] = first, second
        if self._arm is not None:
            action[ARM_SLICE] = self._arm.value
        action[GRIPPER_INDEX] = self._gripper_command()
        return action


@dataclass(frozen=True)
class Tick:
    """What one control tick saw and did: the observation fed, the (clipped) action applied, the events."""

    observation: dict
    action: np.ndarray
    events: list[Event]


class RobotInGraph:
    """Closes the loop between a FetchRobot and a graph run by `scheduler`.

    sensors: as ObservationBinding (keys of FetchRobot.observe()); cameras: CameraPorts, rendered
    every tick (and only these); actions: ActionVariables.
    """

    def __init__(self, robot, scheduler: Scheduler, sensors: Sequence[SensorPort] | Mapping[str, str],
                 actions: ActionVariables, cameras: Sequence[CameraPort] = ()):
        self.robot, self.scheduler = robot, scheduler
        graph = scheduler.graph
        self.observations = ObservationBinding(graph, sensors)
        self.actions = ActionReader(graph, actions)
        self.cameras = tuple(cameras)
        for camera in self.cameras:
            _check_port(graph, camera.port, f"camera {camera.camera!r}")

    def tick(self) -> Tick:
        """Sensors -> ports -> scheduler.step() -> action variables -> robot.step(action)."""
        observation = self.robot.observe()
        self.observations.feed(observation)
        graph = self.scheduler.graph
        for camera in self.cameras:
            frame = (self.robot.point_cloud(camera.camera) if camera.kind == "point_cloud"
                     else self.robot.rgbd(camera.camera))
            graph.observe(camera.port, frame)
        events = self.scheduler.step()
        action = clip_action(self.actions.read())
        self.robot.step(action)
        return Tick(observation, action, events)
