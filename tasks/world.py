"""The simulator adapter the stages read: `SimWorld` implements `tasks.stages.WorldState` over a
compiled scene (MjModel, MjData) and the robot's magic grasp."""
from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from tasks.furniture.parts import HANDLE_SITE_PREFIX


class WorldError(KeyError):
    """A body or joint name that the scene does not have."""


class SimWorld:
    """Reads body centres, joint positions and hypothetical handle positions from `data`.

    held: a callable returning the name of the body the gripper holds (None when empty), so the
    adapter always reflects the grasp's present state.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, held: Callable[[], str | None]) -> None:
        self.model, self.data, self._held = model, data, held

    @property
    def held(self) -> str | None:
        return self._held()

    def _id(self, kind: mujoco.mjtObj, name: str, what: str) -> int:
        index = mujoco.mj_name2id(self.model, kind, name)
        if index < 0:
            raise WorldError(f"the scene has no {what} named {name!r}")
        return index

    def position(self, body: str) -> np.ndarray:
        """Centre of mass (3,) of `body`, world frame (after the last kinematics pass)."""
        return self.data.xipos[self._id(mujoco.mjtObj.mjOBJ_BODY, body, "body")].copy()

    def joint(self, name: str) -> float:
        """Position of the 1-dof joint `name` (metres for a slide, radians for a hinge)."""
        joint = self._id(mujoco.mjtObj.mjOBJ_JOINT, name, "joint")
        return float(self.data.qpos[self.model.jnt_qposadr[joint]])

    def handle_at(self, body: str, q: float) -> np.ndarray:
        """World position (3,) of the handle site of `body` if its (single, 1-dof) joint were at q.

        The joint frame is fixed in the parent, so the handle translates along the slide axis by
        q - q_now, or rotates about the hinge axis through its anchor by q - q_now (Rodrigues).
        """
        body_id = self._id(mujoco.mjtObj.mjOBJ_BODY, body, "body")
        site = self._id(mujoco.mjtObj.mjOBJ_SITE, HANDLE_SITE_PREFIX + body, "handle site")
        if self.model.body_jntnum[body_id] != 1:
            raise WorldError(f"body {body!r} is not articulated by exactly one joint")
        joint = self.model.body_jntadr[body_id]
        delta = q - float(self.data.qpos[self.model.jnt_qposadr[joint]])
        handle = self.data.site_xpos[site].copy()
        axis = self.data.xaxis[joint]
        if self.model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_SLIDE:
            return handle + delta * axis
        arm = handle - self.data.xanchor[joint]
        c, s = np.cos(delta), np.sin(delta)
        rotated = arm * c + np.cross(axis, arm) * s + axis * np.dot(axis, arm) * (1 - c)
        return self.data.xanchor[joint] + rotated
