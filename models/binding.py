"""The world enters the graph through observation ports and leaves it through action variables.

Plain data, no simulator (DESIGN.md section 9): an agent fed Gymnasium observation dicts uses it
as it is, and robots.graph_binding closes the loop on a MuJoCo robot with the same classes.
- `SensorPort(key, port, convert)`: observation entry `key` (or a tuple of keys, whose values go
  to the port as one tuple, e.g. ("joint", "joint_vel") for a proprioceptive port) fed to `port`.
- `ObstacleFeed(source, port)`: an obstacle source's current query (models.obstacles) fed every tick.
- `ObservationBinding(graph, readings).feed(observation)`: graph.observe(port, value) for each.
- `ActionVariables` / `ActionReader`: the graph variables that make up the 10-D action
  [V (m/s), omega (rad/s), 7 arm joint velocities (rad/s), gripper (> 0 grasp, < 0 release, 0 keep)],
  wheel velocities turned into (V, omega) by the one unicycle conversion `unicycle`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from fg_engine import Categorical, Control, Gaussian, Graph
from fg_engine.compiled import kernel
from models.obstacles import ObstacleSource

ACTION_DIM = 10                   # the benchmark's action layout (robots.action holds its bounds)
ARM_SLICE = slice(2, 9)
GRIPPER_INDEX = 9
_NO_ARM = [0.0] * (ARM_SLICE.stop - ARM_SLICE.start)
GRIPPER_STATES = {"release": -1.0, "keep": 0.0, "grasp": 1.0}
BASE_FORMS = ("unicycle", "wheels")


class BindingError(ValueError):
    """A port, observation key or action variable that the graph or the observation does not have."""


def holding_index(value) -> int:
    """`is_holding` (1,) as an outcome index (0 empty, 1 holding) for a categorical port."""
    return int(np.asarray(value).reshape(-1)[0] > 0.5)


def unicycle(right: float, left: float, radius: float, separation: float) -> tuple[float, float]:
    """Wheel angular velocities (rad/s) -> (V, omega): V = r (w_R + w_L) / 2, omega = (r / l) (w_R - w_L).

    The one unicycle conversion (DESIGN.md section 9): wheel turns over a tick (rad) give the
    forward displacement and the heading change of that tick the same way (models.haif.base.DiffDrive);
    the fused base kernel (models.haif.compiled_base_kernels._drive) calls it compiled
    (`unicycle_compiled`).
    """
    return 0.5 * radius * (right + left), radius / separation * (right - left)


#: `unicycle` through numba, for kernels
unicycle_compiled = kernel(unicycle)


@dataclass(frozen=True)
class SensorPort:
    """Observation entry `key` (str) or entries (tuple of str, fed as a tuple) to graph port `port`,
    through `convert` when given."""

    key: str | tuple[str, ...]
    port: str
    convert: Callable[[Any], Any] | None = None
    #: observation -> the entry (or the tuple of entries), made once (read every tick)
    _get: Callable[[Mapping[str, Any]], Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        keys = (self.key,) if isinstance(self.key, str) else tuple(self.key)
        getter = itemgetter(*keys)
        object.__setattr__(self, "_get", getter if isinstance(self.key, str) or len(keys) > 1
                           else lambda observation: (getter(observation),))

    def read(self, observation: Mapping[str, Any]):
        try:
            value = self._get(observation)
        except KeyError as missing:
            raise BindingError(f"observation {missing.args[0]!r} (bound to port {self.port!r}) is missing; "
                               f"the observation has {sorted(observation)}") from None
        return value if self.convert is None else self.convert(value)


@dataclass(frozen=True)
class ObstacleFeed:
    """`source.current()` (an ObstacleQuery) fed to `port` every tick, whatever the observation."""

    source: ObstacleSource
    port: str

    def read(self, observation: Mapping[str, Any]):
        return self.source.current()


def check_port(graph: Graph, port: str, what: str) -> None:
    if port not in graph.ports():
        raise BindingError(f"{what} is bound to port {port!r}, which graph {graph.name!r} does not have; "
                           f"its ports are {sorted(graph.ports())}")


class ObservationBinding:
    """Feeds an observation dict to the graph's ports.

    readings: SensorPorts and ObstacleFeeds, or a mapping {observation key: port} (unconverted).
    """

    def __init__(self, graph: Graph, readings: Sequence[SensorPort | ObstacleFeed] | Mapping[str, str]):
        if isinstance(readings, Mapping):
            readings = [SensorPort(key, port) for key, port in readings.items()]
        self.graph = graph
        self.sensors: tuple = tuple(readings)
        for reading in self.sensors:
            check_port(graph, reading.port, f"observation {getattr(reading, 'key', 'obstacles')!r}")
        self._version, self._feeds = None, ()

    def feed(self, observation: Mapping[str, Any]) -> None:
        """graph.observe(port, value) for every bound reading of `observation`."""
        if self._version != self.graph.version:
            # each reading with the observe methods of its port's factors, until the next
            # declaration (every tick: graph.observe's lookups were a tenth of the reading)
            self._feeds = tuple((reading.read, tuple(f.observe for f in self.graph.port_factors(reading.port)))
                                for reading in self.sensors)
            self._version = self.graph.version
        for read, observers in self._feeds:
            value = read(observation)
            for observe in observers:
                observe(value)


@dataclass(frozen=True)
class ActionVariables:
    """Which graph variables make up the 10-D action (None: that part of the action is zero).

    arm: Gaussian, dim 7, joint velocity commands (rad/s). base: Gaussian, dim 2, either
    (V m/s, omega rad/s) (base_form "unicycle") or wheel angular velocities (dphi_R/dt, dphi_L/dt)
    in rad/s (base_form "wheels", converted by `unicycle` with the reader's wheel geometry).
    gripper: Gaussian, dim 1 (its value is the command, e.g. a controller's goal-set gripper
    term), or a Categorical/Control whose states are among "release", "keep", "grasp" (a
    Control's taken `value`, else its most probable state). Row 0 of a Gaussian's mean is read.
    """

    arm: str | None = None
    base: str | None = None
    base_form: str = "unicycle"
    gripper: str | None = None

    def __post_init__(self) -> None:
        if self.base_form not in BASE_FORMS:
            raise BindingError(f"base_form must be one of {BASE_FORMS}, got {self.base_form!r}")


class ActionReader:
    """Reads the action variables of a graph into the (10,) action [V, omega, 7 arm, gripper].

    radius, separation: the wheel geometry (m), needed for base_form "wheels"."""

    def __init__(self, graph: Graph, variables: ActionVariables, radius: float | None = None,
                 separation: float | None = None):
        self.graph, self.variables = graph, variables
        if variables.base is not None and variables.base_form == "wheels" and (radius is None or separation is None):
            raise BindingError(f"wheel action variable {variables.base!r} needs the wheel radius and separation")
        self._radius, self._separation = radius, separation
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
        """The (10,) action in physical units, unclipped (the robot clips to its bounds)."""
        first = second = 0.0
        if self._base is not None:
            first, second = self._base.value.tolist()
            if self.variables.base_form == "wheels":
                first, second = unicycle(first, second, self._radius, self._separation)
        arm = self._arm.value.tolist() if self._arm is not None else _NO_ARM
        return np.array([first, second, *arm, self._gripper_command()])      # ARM_SLICE, GRIPPER_INDEX
