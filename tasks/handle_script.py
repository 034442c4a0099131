"""A scripted, physical handle manipulation: the Fetch stands in front of a drawer or the fridge
door, drives its gripper to the handle, grasps it (magic grasp: a weld to the handle's link) and
moves the gripper along the path that turns the joint to a goal, all through FetchRobot.step.

Only the stand pose is privileged (a base teleport before the grasp); from then on every motion is
the 10-D action from tasks.handle_tracking.PoseTracker, and the drawer or door moves because the
weld drags it.
"""
from __future__ import annotations

import numpy as np

from robots.fetch import ARM_REST
from tasks.env import TaskEnv
from tasks.handle_tracking import HandlePath, PoseTracker
from tasks.furniture.parts import Articulation

STAND_OUT = {"drawer": 0.75, "door": 0.8}     # m in front of the handle
STAND_TOWARD_HINGE = 0.5                      # m sideways towards the door's hinge
STAND_SEARCH = tuple((back, side) for back in (0.0, 0.1, 0.2) for side in (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3))
REACHED = 0.01                                # m: the gripper is at the handle
HOLD_STEPS = 40                               # control steps the final pose is held


class HandleScriptError(RuntimeError):
    """The script could not stand, reach or grasp (the message says which)."""


class HandleScript:
    """Drive articulation `art` of the running `env` (a reset TaskEnv, unwrapped)."""

    def __init__(self, env: TaskEnv, art: Articulation, step=None) -> None:
        """step: how a (10,) action is applied (default FetchRobot.step; the oracle passes env.step)."""
        self.env, self.art = env, art
        self.model, self.data, self.robot = env.model, env.data, env.robot
        self._step = self.robot.step if step is None else step
        self.tracker = PoseTracker(self.model, self.data)
        self.path: HandlePath | None = None

    @property
    def q(self) -> float:
        return self.env.world.joint(self.art.joint)

    def _outward(self) -> tuple[np.ndarray, np.ndarray]:
        """(handle position (3,) now, horizontal unit normal (3,) of the front it is on now)."""
        handle = self.data.site_xpos[self.model.site(self.art.handle).id].copy()
        if self.art.kind == "drawer":                    # a drawer opens along its slide axis
            out = self.data.xaxis[self.model.joint(self.art.joint).id].copy()
        else:                                            # the door's outer normal (its frame's y)
            out = self.data.xmat[self.model.body(self.art.body).id].reshape(3, 3)[:, 1].copy()
        out[2] = 0.0
        return handle, out / np.linalg.norm(out)

    def stand(self) -> None:
        """Teleport the base in front of the handle, facing it, the arm at rest (privileged); for the
        door, in front of where its handle is when closed, offset towards the hinge, whatever the
        door's angle."""
        self.robot.set_arm(ARM_REST)
        handle, out = self._outward()
        if self.art.kind == "door":
            parent = self.model.body_parentid[self.model.body(self.art.body).id]
            out = self.data.xmat[parent].reshape(3, 3)[:, 1].copy()
            out[2] = 0.0
            out /= np.linalg.norm(out)
            handle = self.env.world.handle_at(self.art.body, 0.0)
        base = handle[:2] + STAND_OUT[self.art.kind] * out[:2]
        lateral = np.cross([0.0, 0.0, 1.0], out)[:2]
        if self.art.kind == "door":
            anchor = self.data.xanchor[self.model.joint(self.art.joint).id]
            base = base + STAND_TOWARD_HINGE * np.sign(np.dot(anchor[:2] - handle[:2], lateral)) * lateral
        for back, side in STAND_SEARCH:                  # the straight stand first, then nearby ones
            x, y = base + back * out[:2] + side * lateral
            yaw = float(np.arctan2(handle[1] - y, handle[0] - x))
            if self.env.control.place_base(x, y, yaw):
                return
        raise HandleScriptError(f"no collision-free stand in front of {self.art.body}: "
                                f"{self.env.control.robot_collisions()}")

    def grasp(self, max_steps: int = 200) -> int:
        """Drive the gripper to the handle (x axis into the front, z up) and close it; returns the
        steps used."""
        handle, out = self._outward()
        x_axis, z_axis = -out, np.array([0.0, 0.0, 1.0])
        target = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
        for step in range(max_steps):
            if np.linalg.norm(self.tracker.pose()[0] - handle) < REACHED:
                break
            self._step(self.tracker.action(handle, target))
        else:
            raise HandleScriptError(f"the gripper did not reach the handle of {self.art.body}")
        self._step(self.tracker.action(handle, target, gripper=1.0))
        if self.robot.held != self.art.body:
            raise HandleScriptError(f"grasped {self.robot.held!r} instead of {self.art.body!r}")
        self.path = HandlePath(self.model, self.data, self.art.body)
        return step + 1

    def move_joint(self, q_goal: float, rate: float) -> list[float]:
        """Move the hand along the path that turns the joint to q_goal at `rate` (units/s), then hold;
        returns the joint positions seen after each step."""
        if self.path is None:
            raise HandleScriptError("grasp() the handle before moving it")
        q_start = self.q
        duration = max(abs(q_goal - q_start) / rate, 1.0 / 30.0)
        steps = max(1, int(np.ceil(duration * 30.0)))
        seen = []
        for step in range(steps + HOLD_STEPS):
            fraction = min(1.0, (step + 1) / steps)
            q_wanted = q_start + fraction * (q_goal - q_start)
            pos, rot = self.path.pose(q_wanted)
            feedforward = self.path.twist(q_wanted, (q_goal - q_start) / duration if step < steps else 0.0)
            self._step(self.tracker.action(pos, rot, feedforward=feedforward))
            seen.append(self.q)
        return seen

    def release(self) -> None:
        self._step(self.tracker.action(*self.tracker.pose(), gripper=-1.0))
