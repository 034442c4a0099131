"""The differential-drive base: unicycle integration, wheel rotations, walls."""
from __future__ import annotations

import numpy as np
import pytest

from models.binding import unicycle as unicycle_from_wheel_rates
from robot_scenes import add_box, build
from robots.action import make_action
from robots.base_drive import wheel_increments
from robots.fetch import ARM_REST, WHEEL_RADIUS, WHEEL_SEPARATION, YAW_WINDUP

CONTROL_DT = 1.0 / 30.0


def unicycle_from_wheels(d_right, d_left, dt):
    """(V, omega) of wheel increments (rad) over dt by the one conversion, models.binding.unicycle."""
    return unicycle_from_wheel_rates(d_right / dt, d_left / dt, WHEEL_RADIUS, WHEEL_SEPARATION)


def unicycle(v, omega, t, x0=0.0, y0=0.0, yaw0=0.0):
    """Closed-form pose after t seconds of constant V and omega."""
    if abs(omega) < 1e-12:
        return x0 + v * t * np.cos(yaw0), y0 + v * t * np.sin(yaw0), yaw0
    yaw = yaw0 + omega * t
    return x0 + v / omega * (np.sin(yaw) - np.sin(yaw0)), y0 - v / omega * (np.cos(yaw) - np.cos(yaw0)), yaw


@pytest.mark.parametrize("v, omega", [(0.6, 0.4), (-0.4, -0.9), (0.8, 0.0), (0.0, 1.2)])
def test_base_follows_the_unicycle_model_on_open_floor(v, omega):
    _, _, robot = build()
    start = (0.5, -1.0, 0.3)
    robot.set_base_pose(*start)
    steps = 300                                               # 10 s at 30 Hz
    path, heading = 0.0, 0.0
    previous = robot.observe()["base_pose"]
    wheels0 = robot.observe()["wheel_pos"].copy()
    for _ in range(steps):
        robot.step(make_action(v, omega))
        pose = robot.observe()["base_pose"]
        path += np.hypot(*(pose[:2] - previous[:2]))
        heading += (pose[2] - previous[2] + np.pi) % (2 * np.pi) - np.pi
        previous = pose
    distance, turn = abs(v) * 10.0, omega * 10.0
    assert path == pytest.approx(distance, rel=0.01, abs=0.01)   # abs: 1 cm of drift when only turning
    assert heading == pytest.approx(turn, rel=0.01, abs=1e-3)
    x, y, yaw = unicycle(v, omega, 10.0, *start)
    assert np.hypot(previous[0] - x, previous[1] - y) <= 0.01 * max(distance, 0.1)
    # Wheels: total rotation = (V +- omega l / 2) T / r.
    wheels = robot.observe()["wheel_pos"] - wheels0
    expected = np.array([v + omega * WHEEL_SEPARATION / 2, v - omega * WHEEL_SEPARATION / 2]) * 10.0 / WHEEL_RADIUS
    np.testing.assert_allclose(wheels, expected, rtol=0.01, atol=0.05)


def test_wheel_rates_give_back_the_commanded_velocities_each_step():
    _, _, robot = build()
    for _ in range(30):                                       # settle the servos
        robot.step(make_action(0.5, -0.7))
    for _ in range(10):
        before = robot.observe()["wheel_pos"].copy()
        robot.step(make_action(0.5, -0.7))
        d_right, d_left = robot.observe()["wheel_pos"] - before
        v, omega = unicycle_from_wheels(d_right, d_left, CONTROL_DT)
        assert v == pytest.approx(0.5, rel=0.01)
        assert omega == pytest.approx(-0.7, rel=0.01)


def test_wheel_increments_invert_the_differential_drive_equations():
    for v, omega in [(0.3, 0.0), (0.5, 1.0), (-0.2, -1.5), (0.0, 0.8)]:
        x, y, yaw = unicycle(v, omega, CONTROL_DT, 1.0, 2.0, 0.4)
        d_right, d_left = wheel_increments(1.0, 2.0, 0.4, x, y, yaw)
        np.testing.assert_allclose(unicycle_from_wheels(d_right, d_left, CONTROL_DT), (v, omega), atol=1e-9)


def test_base_does_not_slide_sideways():
    model, data, robot = build()
    for step in range(60):
        robot.step(make_action(0.8, 1.0))
        if step < 3:
            continue                                          # the first 0.1 s: servos accelerating from rest
        x_dot, y_dot = data.qvel[model.joint("base_x_joint").dofadr[0]], data.qvel[model.joint("base_y_joint").dofadr[0]]
        yaw = robot.observe()["base_pose"][2]
        # < 1 % of V: what remains (~4 mm/s here) is the time discretisation, about V omega dt.
        assert abs(-np.sin(yaw) * x_dot + np.cos(yaw) * y_dot) < 0.01 * 0.8


def test_driven_into_a_wall_the_base_stops_against_it():
    wall_face = 2.0
    _, _, robot = build(lambda spec: add_box(spec, "wall", (wall_face + 0.1, 0, 0.5), (0.1, 3.0, 0.5)))
    for _ in range(150):                                      # 5 s at full speed: 5 m of command
        robot.step(make_action(1.0, 0.0))
    x = robot.observe()["base_pose"][0]
    base_radius = 0.28                                        # the base cylinder
    assert wall_face - base_radius - 0.05 < x < wall_face - base_radius + 0.02
    wheels = robot.observe()["wheel_pos"].copy()
    for _ in range(30):
        robot.step(make_action(1.0, 0.0))
    assert robot.observe()["base_pose"][0] == pytest.approx(x, abs=5e-3)   # pinned, not creeping through
    np.testing.assert_allclose(robot.observe()["wheel_pos"], wheels, atol=0.1)   # and the wheels stop with it


@pytest.mark.parametrize("arm, settled", [(ARM_REST, 15), (np.zeros(7), 45),
                                          (np.array([1.2, -0.3, 0.0, 0.2, 0.0, 0.3, 0.0]), 45)])
@pytest.mark.parametrize("v, omega", [(0.6, 0.4), (1.0, -1.5)])
def test_heading_follows_omega_whatever_the_arm_pose(arm, settled, v, omega):
    """Moving the centre of mass (arm stretched out, arm to the side) loads the yaw servo; starting
    from rest with both commands at once must not make it saturate and chatter (a stiffer pure
    velocity servo once lost 35 % of the turn here). A stretched-out arm lags the turn at first
    (the shoulder pan's 33.8 N m effort limit) and swings back, so its rate is checked once settled."""
    _, _, robot = build(arm=arm)
    headings = [robot.observe()["base_pose"][2]]
    for _ in range(90):                                       # 3 s
        robot.step(make_action(v, omega))
        headings.append(robot.observe()["base_pose"][2])
    turned = np.unwrap(headings)
    assert turned[-1] - turned[0] == pytest.approx(3.0 * omega, rel=0.01)
    np.testing.assert_allclose(np.diff(turned[settled:]) * 30.0, omega, rtol=0.01)   # steady, every step


def test_turning_the_arm_into_a_wall_stops_the_turn_without_wind_up():
    """Arm stretched to the left, base turning right: the arm meets a wall at x = 0.55 and the turn
    stops there; commanded back, the base turns away at once (no stored turn holds it at the wall)."""
    wall_face = 0.55
    model, data, robot = build(lambda spec: add_box(spec, "wall", (wall_face + 0.05, 0, 0.5), (0.05, 3.0, 0.5)),
                               arm=np.array([1.5, 0, 0, 0, 0, 0, 0]))
    wrist = model.body("wrist_roll_link").id
    deepest = -np.inf
    for _ in range(90):                                       # 3 s of a 1.5 rad/s command: 4.5 rad
        robot.step(make_action(0.0, -1.5))
        deepest = max(deepest, data.xpos[wrist][0])
    blocked = robot.observe()["base_pose"].copy()
    assert blocked[2] > -np.pi / 2                            # the turn stopped short of a quarter turn
    assert deepest < wall_face                                # the arm stayed on its side of the wall
    for _ in range(30):                                       # 1 s at +0.5 rad/s
        robot.step(make_action(0.0, 0.5))
    after = robot.observe()["base_pose"]
    # It turns back by the command, less at most the heading lag that the wind-up bound allows.
    assert 0.5 - 2 * YAW_WINDUP < after[2] - blocked[2] < 0.5 + 0.01


def test_an_arm_held_at_a_wall_does_not_store_the_commanded_travel():
    """The stretched arm panned right into a wall for 1 s, then commanded back: it leaves the wall at
    once and turns back by the command, less at most the servo's bounded lead (no stored travel
    keeps it pressed there)."""
    model, data, robot = build(lambda spec: add_box(spec, "wall", (0.6, -0.45, 0.5), (0.6, 0.05, 0.5)),
                               arm=np.zeros(7))
    top = model.actuator_ctrlrange[model.actuator("shoulder_pan_joint_vel").id, 1]
    pan = model.jnt_qposadr[model.joint("shoulder_pan_joint").id]
    push = np.zeros(7)
    push[0] = -top
    for _ in range(30):
        robot.step(make_action(arm=push))
    blocked = data.qpos[pan]
    assert blocked > -1.0 * top + 0.3                         # the wall stopped the pan well short of the command
    for _ in range(15):                                       # 0.5 s back at top speed
        robot.step(make_action(arm=-push))
    moved = data.qpos[pan] - blocked
    servo = model.actuator("shoulder_pan_joint_vel").id
    # the servo's largest lead: torque limit plus damping at top speed, over its stiffness (rad)
    lead = (model.actuator_forcerange[servo, 1] - model.actuator_biasprm[servo, 2] * top) / model.actuator_gainprm[servo, 0]
    assert 0.5 * top - 2 * lead - 0.05 < moved < 0.5 * top       # unbounded, it stayed at the wall (0.0 rad)
