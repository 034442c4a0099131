"""Magic grasp: one weld equality from the hand to whatever is held, switched at run time.

Free objects snap (their centre of mass to the end-effector point, orientation kept); a handle's
link (a site `handle_<link>`) is held by a point, as habitat's snap to a marker holds it (a ball
joint: the weld's torque scale 0, its anchor at the handle site), so drawers and doors are dragged
along their own joints while the hand turns freely against them. What is held keeps colliding
with the world.
"""
from __future__ import annotations

import mujoco
import numpy as np

GRASP_RADIUS = 0.15      # m, from the end-effector point to an object's centre or a handle site


class GraspError(ValueError):
    """A graspable body or handle that the model does not have, or has in an unusable form."""


def _body_id(model: mujoco.MjModel, name: str, what: str) -> int:
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body < 0:
        raise GraspError(f"{what} {name!r}: no body of that name in the model")
    return body


class MagicGrasp:
    """Attach/release bodies to `hand_body` through the weld equality `equality`.

    graspable: bodies that are children of the world with a free joint; handles: site names
    `handle_<link>` where <link> is a body of the model. refuse (fault injection): refuse(name) ->
    bool, drawn once per grasp attempt on a free object (a run of steps with a grasp command and an
    object in reach, ended by a command <= 0); True makes the attempt close on nothing. Handles are
    never refused.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, graspable=(), handles=(),
                 ee_site: str = "ee", hand_body: str = "gripper_link", equality: str = "grasp",
                 radius: float = GRASP_RADIUS, refuse=None):
        self._model, self._data, self._radius = model, data, float(radius)
        self._refuse, self._refused = refuse, None     # _refused: this attempt's draw (None: no attempt yet)
        self._eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, equality)
        if self._eq < 0 or model.eq_type[self._eq] != mujoco.mjtEq.mjEQ_WELD:
            raise GraspError(f"the model has no weld equality named {equality!r}")
        self._hand = _body_id(model, hand_body, "hand body")
        self._ee = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee_site)
        if self._ee < 0:
            raise GraspError(f"end-effector site {ee_site!r} is not in the model")
        self._objects = tuple(graspable)
        self._object_ids = np.array([self._free_body(name) for name in self._objects], dtype=int)
        self._object_qpos = np.array([model.jnt_qposadr[model.body_jntadr[b]] for b in self._object_ids], dtype=int)
        self._object_dof = np.array([model.jnt_dofadr[model.body_jntadr[b]] for b in self._object_ids], dtype=int)
        self._handles = tuple(handles)
        self._handle_sites = np.array([self._handle_site(name) for name in self._handles], dtype=int)
        self._handle_links = np.array([_body_id(model, name[len("handle_"):], f"link of handle {name!r}")
                                       for name in self._handles], dtype=int)
        self._held_body = -1
        self._held_name: str | None = None

    def _free_body(self, name: str) -> int:
        body = _body_id(self._model, name, "graspable object")
        joint = self._model.body_jntadr[body]
        if self._model.body_jntnum[body] != 1 or self._model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise GraspError(f"graspable object {name!r} must have exactly one free joint")
        if self._model.body_parentid[body] != 0:
            raise GraspError(f"graspable object {name!r} must be a child of the world body")
        return body

    def _handle_site(self, name: str) -> int:
        if not name.startswith("handle_"):
            raise GraspError(f"handle {name!r}: handle sites are named handle_<link body>")
        site = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_SITE, name)
        if site < 0:
            raise GraspError(f"handle site {name!r} is not in the model")
        return site

    @property
    def held(self) -> str | None:
        """Name of the held body (an object, or a handle's link), None when nothing is held."""
        return self._held_name

    def command(self, gripper: float) -> None:
        """> 0: grasp the closest candidate within the radius (if nothing is held); < 0: release."""
        if gripper > 0.0 and self._held_body < 0:
            self.try_grasp()
        elif gripper < 0.0 and self._held_body >= 0:
            self.release()
        if gripper <= 0.0:
            self._refused = None                      # the attempt is over; the next one draws again

    def try_grasp(self) -> str | None:
        """Attach the closest object centre or handle site within the radius; returns its name."""
        ee = self._data.site_xpos[self._ee]
        best, best_distance = None, self._radius
        if self._object_ids.size:
            distances = np.linalg.norm(self._data.xipos[self._object_ids] - ee, axis=1)
            k = int(np.argmin(distances))
            if distances[k] <= best_distance:
                best, best_distance = ("object", k), distances[k]
        if self._handle_sites.size:
            distances = np.linalg.norm(self._data.site_xpos[self._handle_sites] - ee, axis=1)
            k = int(np.argmin(distances))
            if distances[k] < best_distance:
                best, best_distance = ("handle", k), distances[k]
        if best is None:
            return None
        if best[0] == "object" and self._refuse is not None:
            if self._refused is None:
                self._refused = bool(self._refuse(self._objects[best[1]]))
            if self._refused:
                return None
        if best[0] == "object":
            self._attach_object(best[1])
        else:
            self._attach_link(best[1])
        return self._held_name

    def _hand_frame(self):
        return self._data.xpos[self._hand].copy(), self._data.xquat[self._hand].copy()

    def _attach(self, body: int, anchor, relpos, relquat, torquescale: float = 1.0) -> None:
        self._model.eq_obj2id[self._eq] = body
        eq_data = self._model.eq_data[self._eq]
        eq_data[0:3], eq_data[3:6], eq_data[6:10] = anchor, relpos, relquat
        eq_data[10] = torquescale                           # 0: the orientation is free (a ball joint)
        self._data.eq_active[self._eq] = 1
        self._held_body = body
        self._held_name = mujoco.mj_id2name(self._model, mujoco.mjtObj.mjOBJ_BODY, body)

    def _relative_quat(self, body: int) -> np.ndarray:
        _, hand_quat = self._hand_frame()
        inverse, relquat = np.zeros(4), np.zeros(4)
        mujoco.mju_negQuat(inverse, hand_quat)
        mujoco.mju_mulQuat(relquat, inverse, self._data.xquat[body])
        return relquat

    def _ee_in_hand(self) -> np.ndarray:
        hand_pos, _ = self._hand_frame()
        return self._data.xmat[self._hand].reshape(3, 3).T @ (self._data.site_xpos[self._ee] - hand_pos)

    def _attach_object(self, k: int) -> None:
        """Snap object k: centre of mass to the end-effector point, orientation kept, at rest."""
        body = int(self._object_ids[k])
        relquat = self._relative_quat(body)
        self._attach(body, self._model.body_ipos[body], self._ee_in_hand(), relquat)
        self.snap_held()

    def snap_held(self) -> None:
        """Teleport a held free object to its welded pose in the hand (after grasping or teleports)."""
        if self._held_body < 0 or self._held_body not in self._object_ids:
            return
        body = self._held_body
        k = int(np.flatnonzero(self._object_ids == body)[0])
        eq_data = self._model.eq_data[self._eq]
        hand_pos, hand_quat = self._hand_frame()
        hand_mat = self._data.xmat[self._hand].reshape(3, 3)
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, hand_quat, eq_data[6:10])
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, quat)
        centre = hand_pos + hand_mat @ eq_data[3:6]
        adr, dof = int(self._object_qpos[k]), int(self._object_dof[k])
        self._data.qpos[adr:adr + 3] = centre - mat.reshape(3, 3) @ eq_data[0:3]
        self._data.qpos[adr + 3:adr + 7] = quat
        self._data.qvel[dof:dof + 6] = 0.0

    def _attach_link(self, k: int) -> None:
        """Hold handle k's link by the handle site's point (where it is now, in the hand's frame and in
        the link's), its orientation free: a weld with torque scale 0 constrains that point only."""
        body, site = int(self._handle_links[k]), int(self._handle_sites[k])
        point = self._data.site_xpos[site]
        hand_pos, _ = self._hand_frame()
        in_hand = self._data.xmat[self._hand].reshape(3, 3).T @ (point - hand_pos)
        in_link = self._data.xmat[body].reshape(3, 3).T @ (point - self._data.xpos[body])
        self._attach(body, in_link, in_hand, self._relative_quat(body), torquescale=0.0)

    def holding_object(self) -> bool:
        """True while a free object (not a handle's link) is held."""
        return self._held_body >= 0 and self._held_body in self._object_ids

    def release(self) -> None:
        self._data.eq_active[self._eq] = 0
        self._held_body, self._held_name = -1, None
