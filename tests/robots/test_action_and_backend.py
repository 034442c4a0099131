"""The 10-D action's bounds and units, and the GL backend choice."""
from __future__ import annotations

import numpy as np
import pytest

from robot_scenes import build
from robots import gl
from robots.action import ACTION_HIGH, ACTION_LOW, ActionError, clip_action, make_action

# DESIGN.md section 9, typed again: V, omega, the URDF arm velocity limits, gripper.
HIGH = [1.0, 1.5, 1.256, 1.454, 1.571, 1.521, 1.571, 2.268, 2.268, 1.0]


def test_bounds_are_the_benchmarks():
    np.testing.assert_array_equal(ACTION_HIGH, HIGH)
    np.testing.assert_array_equal(ACTION_LOW, -np.array(HIGH))
    np.testing.assert_array_equal(clip_action(np.full(10, 9.0)), HIGH)
    inside = 0.5 * np.array(HIGH)
    np.testing.assert_array_equal(clip_action(inside), inside)


def test_bad_actions_are_named_errors():
    with pytest.raises(ActionError, match=r"\(10,\)"):
        clip_action(np.zeros(9))
    with pytest.raises(ActionError, match=r"\[3\]"):
        clip_action(np.where(np.arange(10) == 3, np.nan, 0.0))


@pytest.mark.parametrize("joint", [0, 3, 6])
def test_arm_commands_are_joint_velocities_in_rad_per_s_clipped_at_the_urdf_limit(joint):
    _, _, robot = build()
    for command, expected in ((0.4, 0.4), (10.0, HIGH[2 + joint])):
        arm = np.zeros(7)
        arm[joint] = command
        angles = []
        for _ in range(15):                                   # 0.5 s
            robot.step(make_action(arm=arm))
            angles.append(robot.observe()["joint"][joint])
        moved = np.unwrap(angles)
        # After the servo's start-up transient (~0.1 s), the joint turns at the commanded rate.
        assert (moved[-1] - moved[4]) / (10 / 30) == pytest.approx(expected, rel=0.02)
        assert robot.observe()["joint_vel"][joint] == pytest.approx(expected, rel=0.02)
        for _ in range(15):
            robot.step(make_action(arm=-arm))                 # back to where it started


def test_no_backend_is_an_error_naming_egl_and_osmesa(monkeypatch):
    monkeypatch.setattr(gl, "BACKEND", None)
    monkeypatch.setattr(gl, "PROBE_ERRORS", {})
    monkeypatch.setattr(gl, "_egl_works", lambda: "no EGL display could be initialised")
    monkeypatch.setattr(gl, "_osmesa_works", lambda: "libOSMesa.so.8 not loadable")
    environ = {}
    assert gl.choose_backend(environ=environ, modules={}) == "disable"
    assert environ["MUJOCO_GL"] == "disable"
    with pytest.raises(gl.RenderBackendError, match="egl: no EGL.*osmesa: libOSMesa"):
        gl.require_rendering()


def test_backend_probe_prefers_egl_then_osmesa_and_keeps_a_user_choice(monkeypatch):
    for egl_reason, expected in ((None, "egl"), ("broken", "osmesa")):
        monkeypatch.setattr(gl, "BACKEND", None)
        monkeypatch.setattr(gl, "_egl_works", lambda reason=egl_reason: reason)
        monkeypatch.setattr(gl, "_osmesa_works", lambda: None)
        environ = {}
        assert gl.choose_backend(environ=environ, modules={}) == expected
        assert environ["MUJOCO_GL"] == expected
    monkeypatch.setattr(gl, "BACKEND", None)
    assert gl.choose_backend(environ={"MUJOCO_GL": "osmesa"}, modules={}) == "osmesa"


def test_mujoco_imported_first_still_probes_and_leaves_mujoco_gl_alone(monkeypatch):
    monkeypatch.setattr(gl, "BACKEND", None)
    monkeypatch.setattr(gl, "_egl_works", lambda: None)
    environ = {}
    assert gl.choose_backend(environ=environ, modules={"mujoco": object()}) == "egl"
    assert "MUJOCO_GL" not in environ and environ["PYOPENGL_PLATFORM"] == "egl"
