"""Privileged edits of the running scene (teleports), for the scripted oracle and for tests.

Every method changes the simulator state directly and re-runs mj_forward; nothing here is an
action of the benchmark.
"""
from __future__ import annotations

import mujoco
import numpy as np

from robots.robot import FetchRobot
from tasks.furniture.parts import Articulation, RECEPTACLE_SITE_PREFIX

PENETRATION = 1e-3          # m: contacts deeper than this count as a collision
LIMIT_SLACK = 1e-3          # joint units: a joint rests this far past its (soft) limits at most


class TeleportError(ValueError):
    """A teleport that names an unknown object or joint, or an impossible joint position."""


class PrivilegedControl:
    """Teleports in `model`/`data` for the robot `robot`; `objects`: names of the free objects."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: FetchRobot, objects) -> None:
        self.model, self.data, self.robot = model, data, robot
        self.objects = tuple(objects)
        root = model.body("base_link").id
        self._robot_geoms = set(np.flatnonzero(model.body_rootid[model.geom_bodyid] == root).tolist())

    def _free_address(self, name: str) -> tuple[int, int]:
        if name not in self.objects:
            raise TeleportError(f"{name!r} is not a free object of this episode")
        joint = self.model.body(name).jntadr[0]
        return int(self.model.jnt_qposadr[joint]), int(self.model.jnt_dofadr[joint])

    def teleport_object(self, name: str, pos, quat=None) -> None:
        """Put object `name`'s centre of mass at pos (3,) (orientation quat (4,) w-x-y-z, default
        kept), at rest."""
        adr, dof = self._free_address(name)
        body = self.model.body(name).id
        if quat is not None:
            self.data.qpos[adr + 3:adr + 7] = np.asarray(quat, float) / np.linalg.norm(quat)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, self.data.qpos[adr + 3:adr + 7])
        self.data.qpos[adr:adr + 3] = np.asarray(pos, float) - mat.reshape(3, 3) @ self.model.body_ipos[body]
        self.data.qvel[dof:dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def contents(self, articulation: Articulation) -> list[str]:
        """Objects whose centre lies in the drawer's receptacle volume (`rcp_<drawer>_inside`)."""
        site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE,
                                 f"{RECEPTACLE_SITE_PREFIX}{articulation.body}_inside")
        if site < 0:
            return []
        centre, rot = self.data.site_xpos[site], self.data.site_xmat[site].reshape(3, 3)
        half = self.model.site_size[site]
        inside = []
        for name in self.objects:
            local = rot.T @ (self.data.xipos[self.model.body(name).id] - centre)
            if np.all(np.abs(local) <= half + 0.02):
                inside.append(name)
        return inside

    def set_articulation(self, articulation: Articulation, q: float) -> None:
        """Set the joint of `articulation` to q (within [0, upper], or LIMIT_SLACK past it, where a
        joint rests against a soft limit); objects inside a drawer move with it."""
        if not -LIMIT_SLACK <= q <= articulation.upper + LIMIT_SLACK:
            raise TeleportError(f"{articulation.joint}: q = {q} outside [0, {articulation.upper}]")
        joint = self.model.joint(articulation.joint)
        adr, dof = int(joint.qposadr[0]), int(joint.dofadr[0])
        carried = self.contents(articulation) if articulation.kind == "drawer" else []
        before = {name: self.data.xipos[self.model.body(name).id].copy() for name in carried}
        axis = self.data.xaxis[joint.id].copy()
        delta = q - float(self.data.qpos[adr])
        self.data.qpos[adr], self.data.qvel[dof] = q, 0.0
        for name, pos in before.items():
            self.teleport_object(name, pos + delta * axis)
        mujoco.mj_forward(self.model, self.data)

    def collisions(self, bodies=()) -> list[tuple[str, str]]:
        """(body, other body) pairs in contact deeper than PENETRATION (after mj_forward) between the
        robot together with `bodies` (e.g. what it holds) and anything else."""
        group = set(self._robot_geoms)
        for name in bodies:
            body = self.model.body(name).id
            group.update(np.flatnonzero(self.model.geom_bodyid == body).tolist())
        out = []
        for contact in self.data.contact[:self.data.ncon]:
            g1, g2 = int(contact.geom[0]), int(contact.geom[1])
            if contact.dist > -PENETRATION or (g1 in group) == (g2 in group):
                continue
            mine, other = (g1, g2) if g1 in group else (g2, g1)
            out.append((self.model.body(self.model.geom_bodyid[mine]).name,
                        self.model.body(self.model.geom_bodyid[other]).name))
        return out

    def robot_collisions(self) -> list[tuple[str, str]]:
        """Contacts of the robot (and whatever it holds) with anything else."""
        held = self.robot.held
        return self.collisions(() if held is None or held not in self.objects else (held,))

    def place_base(self, x: float, y: float, yaw: float) -> bool:
        """Teleport the base (a held object comes along); True when the robot and what it holds then
        collide with nothing."""
        self.robot.set_base_pose(x, y, yaw)
        return not self.robot_collisions()
