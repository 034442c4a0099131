"""The robot in the graph: sensors through observation ports, action variables to the robot."""
from __future__ import annotations

import numpy as np
import pytest

from fg_engine import Control, Gaussian, GradientFactor, Graph, Observed, RuleRegistry, Scheduler, UpdateRule
from fg_engine.discrete.likelihood import Likelihood
from fg_engine.variables import Categorical
from robot_scenes import add_box, build, rest_ee_position
from robots.fetch import ARM_REST, WHEEL_RADIUS, WHEEL_SEPARATION
from models.binding import (ActionReader, ActionVariables, BindingError, ObservationBinding, SensorPort,
                            holding_index)
from robots.graph_binding import CameraPort, RobotInGraph

CONTROL_DT = 1.0 / 30.0
SENSOR_DIMS = {"joint": 7, "joint_vel": 7, "wheel_pos": 2, "base_pose": 3, "ee_pos": 3}


class Sensor(GradientFactor, Observed):
    """y ~ N(x, 1/pi) on port `port`: a minimal Gaussian observation factor written for these tests.
    energy 0.5 pi |y - x|^2; gradient w.r.t. the value row: -pi (y - x)."""

    kind = "observation"

    def __init__(self, name, variable, port, precision=1.0, level="robot"):
        super().__init__(name, (variable,), level)
        self.port, self.precision, self.datum = port, precision, None

    def observe(self, value):
        self.datum = np.array(value, dtype=float)

    @property
    def has_datum(self):
        return self.datum is not None

    def energy(self):
        x = self.variables[0].value
        return 0.0 if self.datum is None else 0.5 * self.precision * float(np.sum((self.datum - x) ** 2))

    def gradient(self, target):
        grad = np.zeros_like(target.mean)
        grad[0] = -self.precision * (self.datum - target.value)
        return grad


class Frames(GradientFactor, Observed):
    """Records whatever a camera port is fed (no energy)."""

    kind = "observation"

    def __init__(self, name, variable, port):
        super().__init__(name, (variable,), "robot")
        self.port, self.datum = port, None

    def observe(self, value):
        self.datum = value

    @property
    def has_datum(self):
        return self.datum is not None

    def energy(self):
        return 0.0

    def gradient(self, target):
        return np.zeros_like(target.mean)


class PerceiveThenServo(UpdateRule):
    """Beliefs descend their sensors' energy (one step of size 1/pi is exact), then the arm command
    is k (goal - belief about the joints) and the wheel commands stay as set."""

    def __init__(self, goal, gain=2.0):
        self.goal, self.gain = np.asarray(goal, float), gain

    def sweep(self, graph, level, variables):
        for factor in graph.level_factors(level.name):
            if isinstance(factor, Sensor) and factor.has_datum:
                belief = factor.variables[0]
                belief.set_mean(belief.mean - factor.gradient(belief) / factor.precision)
        command = self.gain * (self.goal - graph.variable("q").value)
        graph.variable("arm_cmd").set_mean(command)


def robot_graph(goal=ARM_REST, wheels=(0.0, 0.0)):
    """Graph with one level `robot`: a belief + Sensor per proprioceptive reading, a categorical
    holding state with a likelihood on port `is_holding`, arm and wheel commands, gripper control."""
    graph = Graph("fetch")
    level = graph.add_level("robot")
    for key, dim in SENSOR_DIMS.items():
        belief = graph.add_variable(Gaussian("q" if key == "joint" else key, dim=dim, level="robot"))
        graph.add_factor(Sensor(f"sense_{key}", belief, port=key))
    holding = graph.add_variable(Categorical("holding", states=("empty", "holding"), level="robot"))
    graph.add_factor(Likelihood("sense_holding", "is_holding", (holding,), np.array([[0.9, 0.1], [0.1, 0.9]]),
                                level="robot"))
    graph.add_variable(Gaussian("arm_cmd", dim=7, level="robot"))
    graph.add_variable(Gaussian("wheel_cmd", dim=2, level="robot", mean=np.array(wheels, float)))
    graph.add_variable(Control("gripper", states=("release", "keep", "grasp"), level="robot"))
    level.rules[Gaussian] = PerceiveThenServo(goal)
    level.rules[Categorical] = NoUpdate()
    return graph


class NoUpdate(UpdateRule):
    def sweep(self, graph, level, variables):
        pass


SENSORS = [SensorPort(key, key) for key in SENSOR_DIMS] + [SensorPort("is_holding", "is_holding", holding_index)]
ACTIONS = ActionVariables(arm="arm_cmd", base="wheel_cmd", base_form="wheels", gripper="gripper")


def loop(robot, graph, cameras=()):
    return RobotInGraph(robot, Scheduler(graph, RuleRegistry(), record_free_energy=False), SENSORS, ACTIONS, cameras)


def test_each_tick_binds_the_current_sensor_readings_to_the_ports():
    model, data, robot = build()
    graph = robot_graph()
    arm_qpos = [model.joint(n).qposadr[0] for n in ("shoulder_pan_joint", "shoulder_lift_joint",
                                                    "upperarm_roll_joint", "elbow_flex_joint", "forearm_roll_joint",
                                                    "wrist_flex_joint", "wrist_roll_joint")]
    robot_loop = loop(robot, graph)
    for _ in range(3):
        q_before, ee_before = data.qpos[arm_qpos].copy(), data.site("ee").xpos.copy()
        robot_loop.tick()
        np.testing.assert_allclose(graph.factors["sense_joint"].datum, q_before, atol=1e-12)
        np.testing.assert_allclose(graph.factors["sense_ee_pos"].datum, ee_before, atol=1e-12)
        np.testing.assert_allclose(graph.variable("q").value, q_before, atol=1e-12)   # perceived exactly
    assert graph.factors["sense_holding"].datum == 0


def test_the_arm_reaches_a_goal_through_the_graph():
    goal = np.array([0.3, -0.5, 0.4, 1.2, -0.3, 0.8, 0.2])
    model, data, robot = build()
    robot_loop = loop(robot, robot_graph(goal))
    errors = []
    for _ in range(150):                                      # 5 s
        tick = robot_loop.tick()
        errors.append(np.abs(tick.observation["joint"] - goal).max())
    assert errors[0] > 0.5 and errors[-1] < 0.01               # MuJoCo's joints end at the goal
    assert np.all(np.diff(errors[:60]) < 1e-6)                 # and approach it monotonically


def test_wheel_commands_become_the_unicycle_velocities_the_wheels_then_report():
    wheels = np.array([8.0, 4.0])                             # rad/s, right and left
    _, _, robot = build()
    robot_loop = loop(robot, robot_graph(wheels=wheels))
    ticks = [robot_loop.tick() for _ in range(40)]
    v, omega = WHEEL_RADIUS * wheels.sum() / 2, WHEEL_RADIUS * (wheels[0] - wheels[1]) / WHEEL_SEPARATION
    np.testing.assert_allclose(ticks[-1].action[:2], [v, omega], rtol=1e-12)
    rates = (ticks[-1].observation["wheel_pos"] - ticks[-11].observation["wheel_pos"]) / (10 * CONTROL_DT)
    np.testing.assert_allclose(rates, wheels, rtol=0.01)      # odometry closes the loop


def test_the_gripper_control_grasps_and_releases():
    ee = rest_ee_position()
    _, data, robot = build(lambda spec: add_box(spec, "obj_0", ee + [0, 0, 0.05], (0.03, 0.03, 0.03), free=True),
                           graspable=("obj_0",))
    graph = robot_graph()
    robot_loop = loop(robot, graph)
    gripper = graph.variable("gripper")
    assert robot_loop.tick().action[9] == -1.0                # no value taken: the most probable (first) state
    assert robot.held is None
    gripper.value = 2
    tick = robot_loop.tick()
    assert tick.action[9] == 1.0 and robot.held == "obj_0"
    robot_loop.tick()
    assert graph.factors["sense_holding"].datum == 1          # the holding flag reached its port
    gripper.value = 0
    assert robot_loop.tick().action[9] == -1.0 and robot.held is None


def test_a_bound_camera_feeds_a_world_point_cloud_each_tick():
    _, _, robot = build(lambda spec: add_box(spec, "box", (2.0, 0.0, 0.5), (0.2, 0.3, 0.5)))
    graph = robot_graph()
    frames = graph.add_variable(Gaussian("scene", dim=1, level="robot"))
    graph.add_factor(Frames("head_frames", frames, "head_cloud"))
    robot_loop = loop(robot, graph, cameras=[CameraPort("head_camera", "head_cloud")])
    robot_loop.tick()
    cloud = graph.factors["head_frames"].datum
    assert cloud.ndim == 2 and cloud.shape[1] == 6 and len(cloud) > 1000
    front = cloud[(cloud[:, 0] > 1.5) & (cloud[:, 2] > 0.1) & (cloud[:, 2] < 0.95)]   # below the top face
    assert len(front) > 300
    np.testing.assert_allclose(front[:, 0], 1.8, atol=0.01)   # the box's front face
    robot.close()


def test_binding_errors_name_what_is_wrong():
    graph = robot_graph()
    with pytest.raises(BindingError, match="'nowhere'"):
        ObservationBinding(graph, {"joint": "nowhere"})
    with pytest.raises(BindingError, match="'ee_quat'"):
        ObservationBinding(graph, {"ee_quat": "ee_pos"}).feed({"joint": np.zeros(7)})
    with pytest.raises(BindingError, match="'ee_pos'.*dim 7"):
        ActionReader(graph, ActionVariables(arm="ee_pos"))
    with pytest.raises(BindingError, match="'missing'"):
        ActionReader(graph, ActionVariables(base="missing"))
    with pytest.raises(BindingError, match="'holding'.*'empty'"):
        ActionReader(graph, ActionVariables(gripper="holding"))
    with pytest.raises(BindingError, match="base_form"):
        ActionVariables(base_form="mecanum")
    with pytest.raises(BindingError, match="wheel radius"):
        ActionReader(graph, ActionVariables(base="wheel_cmd", base_form="wheels"))
    with pytest.raises(BindingError, match="kind"):
        CameraPort("head_camera", "x", kind="thermal")


def test_unicycle_base_variables_pass_through():
    graph = Graph("g")
    graph.add_level("c")
    graph.add_variable(Gaussian("base", dim=2, level="c", mean=np.array([0.4, -0.2])))
    graph.add_variable(Gaussian("grip", dim=1, level="c", mean=np.array([-0.7])))
    action = ActionReader(graph, ActionVariables(base="base", gripper="grip")).read()
    np.testing.assert_array_equal(action, [0.4, -0.2, 0, 0, 0, 0, 0, 0, 0, -0.7])


def test_the_engines_own_continuous_observation_factors_take_the_readings():
    """fg_engine.continuous's GaussianObservation (y ~ N(x, 1/pi)) and Clamp, fed by the binding."""
    from fg_engine.continuous.factors import Clamp, GaussianObservation
    from fg_engine.continuous.functions import Linear
    from fg_engine.continuous.variables import Clamped

    model, data, robot = build()
    robot.set_base_pose(0.4, -0.3, 0.2)
    graph = Graph("fetch")
    graph.add_level("robot")
    q = graph.add_variable(Gaussian("q", dim=7, level="robot"))
    pose = graph.add_variable(Clamped("base", dim=3, level="robot"))
    sensor = graph.add_factor(GaussianObservation("joint_sensor", "joint", [q], Linear([np.eye(7)]), 10.0, level="robot"))
    graph.add_factor(Clamp("pose_clamp", "base_pose", pose, level="robot"))
    ObservationBinding(graph, {"joint": "joint", "base_pose": "base_pose"}).feed(robot.observe())
    np.testing.assert_allclose(sensor.datum, ARM_REST, atol=1e-12)
    np.testing.assert_allclose(pose.value, [0.4, -0.3, 0.2], atol=1e-12)
    # The factor's energy is 0.5 pi |y - q|^2 at the belief q = 0.
    assert sensor.energy() == pytest.approx(0.5 * 10.0 * float(ARM_REST @ ARM_REST))


def test_a_factor_bound_to_a_port_after_the_first_feed_is_fed_too():
    """The binding keeps each port's observers until the graph's next declaration."""
    from fg_engine.continuous.factors import Clamp
    from fg_engine.continuous.variables import Clamped

    graph = Graph("late")
    graph.add_level("robot")
    first = graph.add_variable(Clamped("first", dim=3, level="robot"))
    graph.add_factor(Clamp("first_clamp", "base_pose", first, level="robot"))
    binding = ObservationBinding(graph, {"base_pose": "base_pose"})
    binding.feed({"base_pose": np.array([1.0, 2.0, 3.0])})
    second = graph.add_variable(Clamped("second", dim=3, level="robot"))
    graph.add_factor(Clamp("second_clamp", "base_pose", second, level="robot"))
    binding.feed({"base_pose": np.array([4.0, 5.0, 6.0])})
    np.testing.assert_array_equal(first.value, [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(second.value, [4.0, 5.0, 6.0])


def test_the_whole_body_controller_closes_the_loop_through_its_ports():
    """declare_whole_body's ports, fed by the multi-key sensors (joint angles with velocities on one
    port) of models.binding, and its action variables read into the robot's action: the readings
    land in the controller's sensors as MuJoCo has them, and an ee goal 0.3 m ahead is reached
    within 0.02 m (MuJoCo's ee site)."""
    from models.goals import GoalSet
    from models.haif.whole_body import declare_whole_body
    from robots.haif import base_geometry

    _, data, robot = build()
    graph = Graph("agent")
    handles = declare_whole_body(graph, "whole_body", "wb", robot.arm_chain(), base_geometry(robot))
    robot_loop = RobotInGraph(robot, Scheduler(graph, record_free_energy=False), handles.sensors(),
                              handles.actions)
    handles.reset(robot.observe())
    target = robot.observe()["ee_pos"] + np.array([0.3, 0.0, 0.0])
    handles.write_goal(GoalSet(ee_position=target))
    for _ in range(150):
        tick = robot_loop.tick()
        obs = tick.observation
        np.testing.assert_array_equal(handles.arm.proprioception.sensed, np.concatenate([obs["joint"], obs["joint_vel"]]))
        np.testing.assert_array_equal(handles.sensed_base_pose.value, obs["base_pose"])
        np.testing.assert_array_equal(handles.sensed_wheels.value, obs["wheel_pos"])
    assert np.linalg.norm(data.site("ee").xpos - target) < 0.02
